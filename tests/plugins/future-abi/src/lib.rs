//! A library built for a future ABI: it exports `imagine_tamp_plugin_v3` and not `_v2`.

use imagine_tamp_plugin_sdk::abi::ImtPluginDescriptor;

/// The entry point of ABI version 3 (never called by a version-2 host).
#[unsafe(no_mangle)]
pub extern "C" fn imagine_tamp_plugin_v3() -> *const ImtPluginDescriptor {
    std::ptr::null()
}
