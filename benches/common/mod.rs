//! What the benchmarks share.

use std::path::{Path, PathBuf};

/// The ACRONYM sample mug's h5 and its dataset root: from `$MJGRASP_ACRONYM` or
/// ../shared/acronym, else the demo mug with `demo_grasps` grasps written into `demo_folder` of the
/// temporary directory.
pub fn sample_mug(demo_folder: &str, demo_grasps: usize) -> (PathBuf, PathBuf) {
    let root = std::env::var_os("MJGRASP_ACRONYM").map(PathBuf::from).unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/acronym"));
    let h5 = root.join("grasps/Mug_10f6e09036350e92b3f21f1137c3c347_0.0002682457830986903.h5");
    if h5.is_file() {
        return (h5, root);
    }
    let demo = std::env::temp_dir().join(demo_folder);
    mjgrasp::demo::write_demo_dataset(&demo, demo_grasps, 0).expect("demo data set");
    (demo.join("grasps/Mug_demo_mug_1.0.h5"), demo)
}
