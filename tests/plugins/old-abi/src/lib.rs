//! A library built with an older SDK: it exports `imagine_tamp_plugin_v1`, the entry of ABI
//! version 1 (whose output sink took a value per callback), and not `_v2`.

use imagine_tamp_plugin_sdk::abi::ImtPluginDescriptor;

/// The entry point of ABI version 1 (never called by a version-2 host).
#[unsafe(no_mangle)]
pub extern "C" fn imagine_tamp_plugin_v1() -> *const ImtPluginDescriptor {
    std::ptr::null()
}
