//! The C header agrees with the Rust ABI: every struct's size and every field's offset, and
//! every constant, as a C compiler sees them. Skipped when no C compiler is installed.

use std::fmt::Write as _;
use std::mem::{offset_of, size_of};
use std::path::PathBuf;
use std::process::Command;

use imagine_tamp_plugin_sdk::abi::*;

/// `(struct, size, [(field, offset)])` for every struct of the ABI.
macro_rules! layouts {
    ($($ty:ident { $($field:ident),* $(,)? }),* $(,)?) => {
        vec![$((
            stringify!($ty),
            size_of::<$ty>(),
            vec![$((stringify!($field), offset_of!($ty, $field))),*],
        )),*]
    };
}

type Layout = (&'static str, usize, Vec<(&'static str, usize)>);

fn rust_layouts() -> Vec<Layout> {
    layouts![
        ImtStr { ptr, len },
        ImtValue {
            kind,
            reserved,
            data,
            len,
            name
        },
        ImtSceneObject {
            name,
            shape,
            movable,
            dimensions,
            pose
        },
        ImtRegion {
            name,
            surface,
            pose,
            half_extents,
            height_range
        },
        ImtFluent {
            predicate,
            args,
            args_len
        },
        ImtContext {
            struct_size,
            flags,
            seed,
            robot_conf,
            robot_conf_len,
            robot_base,
            objects,
            objects_len,
            regions,
            regions_len,
            target,
            fluents,
            fluents_len,
        },
        ImtOutputSink {
            host,
            push_output,
            end_tuple
        },
        ImtStreamInfo {
            name,
            description,
            kind,
            inputs,
            outputs,
            flags
        },
        ImtPluginDescriptor {
            abi_version,
            struct_size,
            plugin_name,
            plugin_version,
            streams,
            stream_count,
            plugin,
            instantiate,
            next,
            destroy_instance,
            evaluate_batch,
            last_error,
            destroy_plugin,
        },
    ]
}

/// `(C macro, Rust value)` for every integer constant.
fn rust_constants() -> Vec<(&'static str, i64)> {
    vec![
        ("IMT_ABI_VERSION", ABI_VERSION.into()),
        ("IMT_STATUS_OK", STATUS_OK.into()),
        ("IMT_STATUS_EXHAUSTED", STATUS_EXHAUSTED.into()),
        ("IMT_STATUS_FAILED", STATUS_FAILED.into()),
        ("IMT_STATUS_BAD_INPUT", STATUS_BAD_INPUT.into()),
        ("IMT_STATUS_INTERNAL", STATUS_INTERNAL.into()),
        ("IMT_KIND_SAMPLER", KIND_SAMPLER.into()),
        ("IMT_KIND_FUNCTION", KIND_FUNCTION.into()),
        ("IMT_KIND_TEST", KIND_TEST.into()),
        ("IMT_KIND_COST", KIND_COST.into()),
        ("IMT_STREAM_HAS_BATCH", STREAM_HAS_BATCH.into()),
        ("IMT_VALUE_SYMBOL", VALUE_SYMBOL.into()),
        ("IMT_VALUE_POSE", VALUE_POSE.into()),
        ("IMT_VALUE_GRASP", VALUE_GRASP.into()),
        ("IMT_VALUE_CONF", VALUE_CONF.into()),
        ("IMT_VALUE_TRAJECTORY", VALUE_TRAJECTORY.into()),
        ("IMT_VALUE_VIEWPOINT", VALUE_VIEWPOINT.into()),
        ("IMT_VALUE_NUMBER", VALUE_NUMBER.into()),
        ("IMT_VALUE_CUSTOM_MIN", VALUE_CUSTOM_MIN.into()),
        ("IMT_POSE_LEN", POSE_LEN as i64),
        ("IMT_GRASP_LEN", GRASP_LEN as i64),
        ("IMT_VIEWPOINT_FIXED_LEN", VIEWPOINT_FIXED_LEN as i64),
        ("IMT_TRAJECTORY_HEADER_LEN", TRAJECTORY_HEADER_LEN as i64),
        ("(long long)IMT_GRASP_TOP", GRASP_TOP as i64),
        ("(long long)IMT_GRASP_SIDE", GRASP_SIDE as i64),
        ("IMT_SHAPE_BOX", SHAPE_BOX.into()),
        ("IMT_SHAPE_CYLINDER", SHAPE_CYLINDER.into()),
        ("IMT_SHAPE_SPHERE", SHAPE_SPHERE.into()),
        ("IMT_SHAPE_CAPSULE", SHAPE_CAPSULE.into()),
        ("IMT_SHAPE_MESH", SHAPE_MESH.into()),
        ("IMT_CONTEXT_HAS_SCENE", CONTEXT_HAS_SCENE.into()),
        ("IMT_CONTEXT_HAS_ROBOT", CONTEXT_HAS_ROBOT.into()),
    ]
}

fn c_compiler() -> Option<String> {
    let candidates = std::env::var("CC")
        .into_iter()
        .chain(["cc".into(), "gcc".into()]);
    candidates.into_iter().find(|cc| {
        Command::new(cc)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    })
}

#[test]
fn the_header_matches_the_rust_abi() {
    let Some(cc) = c_compiler() else {
        println!("skipping: no C compiler found (set CC)");
        return;
    };
    let layouts = rust_layouts();
    let constants = rust_constants();
    let mut program = String::from(
        "#include <stdio.h>\n#include <stddef.h>\n#include \"imagine_tamp_plugin.h\"\nint main(void) {\n",
    );
    let mut expected = String::new();
    for (ty, size, fields) in &layouts {
        writeln!(program, "  printf(\"{ty} %zu\\n\", sizeof({ty}));").unwrap();
        writeln!(expected, "{ty} {size}").unwrap();
        for (field, offset) in fields {
            writeln!(
                program,
                "  printf(\"{ty}.{field} %zu\\n\", offsetof({ty}, {field}));"
            )
            .unwrap();
            writeln!(expected, "{ty}.{field} {offset}").unwrap();
        }
    }
    for (name, value) in &constants {
        writeln!(
            program,
            "  printf(\"{name} %lld\\n\", (long long)({name}));"
        )
        .unwrap();
        writeln!(expected, "{name} {value}").unwrap();
    }
    writeln!(
        program,
        "  printf(\"%s\\n\", IMT_ENTRY_SYMBOL);\n  return 0;\n}}"
    )
    .unwrap();
    writeln!(expected, "{ENTRY_SYMBOL}").unwrap();

    let dir = std::env::temp_dir().join(format!("imt-header-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let source = dir.join("layout.c");
    let binary = dir.join("layout");
    std::fs::write(&source, program).unwrap();
    let include = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("include");
    let compiled = Command::new(&cc)
        .args(["-std=c11", "-Wall", "-Wextra", "-Werror", "-pedantic", "-I"])
        .arg(&include)
        .arg(&source)
        .arg("-o")
        .arg(&binary)
        .output()
        .unwrap();
    assert!(
        compiled.status.success(),
        "{cc} rejected the header:\n{}",
        String::from_utf8_lossy(&compiled.stderr)
    );
    let run = Command::new(&binary).output().unwrap();
    assert!(run.status.success());
    let actual = String::from_utf8(run.stdout).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    for (a, e) in actual.lines().zip(expected.lines()) {
        assert_eq!(a, e, "C sees `{a}`, Rust says `{e}`");
    }
    assert_eq!(actual.lines().count(), expected.lines().count());
}
