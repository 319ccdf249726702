//! Bakes the directory of libmujoco (MUJOCO_DYNAMIC_LINK_DIR, set by .cargo/config.toml) into the
//! rpath of every binary, so that neither users nor tests need LD_LIBRARY_PATH.
fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    if let Ok(dir) = std::env::var("MUJOCO_DYNAMIC_LINK_DIR") {
        println!("cargo::rustc-link-arg=-Wl,-rpath,{dir}");
    }
}
