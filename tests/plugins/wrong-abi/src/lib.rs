//! A library exporting the version-2 entry symbol with a descriptor the host must refuse:
//! abi_version 3 (struct_size as in version 2).

use imagine_tamp_plugin_sdk::abi::{ImtPluginDescriptor, ImtStr};

struct Shared(ImtPluginDescriptor);

// SAFETY: the descriptor is immutable and points only at static data.
unsafe impl Sync for Shared {}

const NAME: &[u8] = b"wrong-abi";

static DESCRIPTOR: Shared = Shared(ImtPluginDescriptor {
    abi_version: 3,
    struct_size: std::mem::size_of::<ImtPluginDescriptor>() as u32,
    plugin_name: ImtStr {
        ptr: NAME.as_ptr(),
        len: NAME.len(),
    },
    plugin_version: ImtStr {
        ptr: std::ptr::null(),
        len: 0,
    },
    streams: std::ptr::null(),
    stream_count: 0,
    plugin: std::ptr::null_mut(),
    instantiate: None,
    next: None,
    destroy_instance: None,
    evaluate_batch: None,
    last_error: None,
    destroy_plugin: None,
});

/// The entry point, with the wrong descriptor.
#[unsafe(no_mangle)]
pub extern "C" fn imagine_tamp_plugin_v2() -> *const ImtPluginDescriptor {
    &DESCRIPTOR.0
}
