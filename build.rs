//! Bakes the directory of libmujoco (MUJOCO_DYNAMIC_LINK_DIR, set by .cargo/config.toml) into the
//! rpath of every binary, so that neither users nor tests need LD_LIBRARY_PATH; and points the
//! HTML report at the three.js modules it inlines (third_party/three, from scripts/fetch-three.sh).
use std::path::Path;

fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    if let Ok(dir) = std::env::var("MUJOCO_DYNAMIC_LINK_DIR") {
        println!("cargo::rustc-link-arg=-Wl,-rpath,{dir}");
    }
    let three = Path::new(&std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it")).join("third_party/three");
    println!("cargo::rerun-if-changed={}", three.join("VERSION").display());
    if !three.join("VERSION").is_file() {
        panic!("{} is missing: run scripts/fetch-three.sh (the HTML report inlines three.js's modules)", three.display());
    }
    println!("cargo::rustc-env=MJGRASP_THREE_DIR={}", three.display());
}
