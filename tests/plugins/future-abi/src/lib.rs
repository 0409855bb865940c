//! A library built for a future ABI: it exports `imagine_tamp_plugin_v2` and not `_v1`.

use imagine_tamp_plugin_sdk::abi::ImtPluginDescriptor;

/// The entry point of ABI version 2 (never called by a version-1 host).
#[unsafe(no_mangle)]
pub extern "C" fn imagine_tamp_plugin_v2() -> *const ImtPluginDescriptor {
    std::ptr::null()
}
