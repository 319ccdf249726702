//! `cargo bench --bench geometry`: what an object's cold geometry costs against its triangle
//! count, on one thread. Each mesh is taken as it is and midpoint-subdivided (every triangle into
//! four, so the shape stays the same) up to about 100 000 triangles, then opened by dropping the
//! triangles of its lowest 2 % (a scan's missing bottom), written as a binary STL and read back,
//! so that mass and decomposition take the winding-number path that open meshes take. Prints per mesh and size the seconds of reading
//! the file (a binary STL written beforehand), the mass by winding number, the mass by signed
//! tetrahedra (of the closed mesh), the plane cuts (`cuts`, one thread) and their surface error,
//! with the parts' count and excess (p95 and max, mm, against the mesh as read), then each
//! stage's growth exponent: the slope of log time on log triangles.
//!
//! The meshes: the dev set's mug 10f6 and bottle 20b7 (../shared/acronym or $MJGRASP_ACRONYM) and
//! any files listed in $MJGRASP_BENCH_MESHES (colon-separated, metres; e.g. GraspGen's
//! example.stl). `-- --max-triangles N` caps the sizes (default 100 000).

use std::path::{Path, PathBuf};
use std::time::Instant;

use mjgrasp::geometry::decomposition::CutsParams;
use mjgrasp::geometry::decomposition::cuts;
use mjgrasp::geometry::mass::{mesh_mass_properties, winding_mass_properties};
use mjgrasp::geometry::mesh::TriMesh;
use mjgrasp::geometry::surface_error::surface_error;

const STAGES: [&str; 5] = ["read", "mass (winding)", "mass (tetrahedra)", "cuts", "surface error"];

fn main() {
    let max_triangles = max_triangles();
    let meshes = bench_meshes();
    if meshes.is_empty() {
        eprintln!("geometry bench: no meshes (../shared/acronym or $MJGRASP_ACRONYM, $MJGRASP_BENCH_MESHES)");
        return;
    }
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("a one-thread pool");
    let scratch = std::env::temp_dir().join(format!("mjgrasp-geometry-bench-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).expect("scratch folder");
    println!("{:<24} {:>9} {:>9} {}  parts; excess p95 / max mm", "mesh", "triangles", "open", STAGES.map(|s| format!("{s:>17}")).join(""));
    for (name, path, scale) in meshes {
        let base = TriMesh::load(&path, scale).unwrap_or_else(|e| panic!("{e:#}"));
        let mut rows = Vec::new();
        for closed in sizes(base, max_triangles) {
            let file = scratch.join(format!("{name}-{}.stl", closed.triangles.len()));
            write_stl(&opened(&closed), &file);
            // Measured on the mesh as read back, welded and in single precision as a user's STL.
            let open = TriMesh::load(&file, 1.0).expect("the STL written reads back");
            let (seconds, (parts, p95, max)) = pool.install(|| measure(&file, &open, &closed));
            println!(
                "{:<24} {:>9} {:>9} {}  {parts}; {p95:.2} / {max:.2}",
                name,
                closed.triangles.len(),
                open.open_edges(),
                seconds.iter().map(|s| format!("{s:>16.3}s")).collect::<String>()
            );
            rows.push((open.triangles.len() as f64, seconds));
        }
        println!("{:<24} {:>19} {}", name, "growth exponent", (0..STAGES.len()).map(|k| format!("{:>17.2}", exponent(&rows, k))).collect::<String>());
    }
    std::fs::remove_dir_all(&scratch).ok();
}

/// Seconds of each of [`STAGES`] for one size, and the parts' count and excess p95 and max, mm.
fn measure(file: &Path, open: &TriMesh, closed: &TriMesh) -> ([f64; 5], (usize, f64, f64)) {
    let timed = |f: &mut dyn FnMut()| {
        let started = Instant::now();
        f();
        started.elapsed().as_secs_f64()
    };
    let read = timed(&mut || {
        TriMesh::load(file, 1.0).expect("the STL written reads back");
    });
    let winding = timed(&mut || {
        winding_mass_properties(open, 1.0).expect("winding mass");
    });
    let tetrahedra = timed(&mut || {
        mesh_mass_properties(closed, 1.0).expect("closed-form mass");
    });
    let mut parts = Vec::new();
    let cuts = timed(&mut || parts = cuts::decompose(open, &CutsParams::default()).expect("cuts"));
    let mut fit = None;
    let error = timed(&mut || fit = Some(surface_error(open, &parts)));
    let excess = fit.expect("measured").excess;
    ([read, winding, tetrahedra, cuts, error], (parts.len(), excess.p95_mm, excess.max_mm))
}

/// The mesh and its subdivisions up to `max` triangles.
fn sizes(base: TriMesh, max: usize) -> Vec<TriMesh> {
    let mut sizes = vec![base];
    while sizes.last().expect("one").triangles.len() * 4 <= max {
        let next = subdivided(sizes.last().expect("one"));
        sizes.push(next);
    }
    sizes
}

/// Every triangle split into four at its edges' midpoints, shared between neighbours (a closed
/// mesh stays closed).
fn subdivided(mesh: &TriMesh) -> TriMesh {
    let mut vertices = mesh.vertices.clone();
    let mut midpoints = std::collections::HashMap::new();
    let mut midpoint = |a: u32, b: u32, vertices: &mut Vec<[f64; 3]>| {
        *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
            let (p, q) = (vertices[a as usize], vertices[b as usize]);
            vertices.push([0, 1, 2].map(|i| (p[i] + q[i]) / 2.0));
            (vertices.len() - 1) as u32
        })
    };
    let mut triangles = Vec::with_capacity(mesh.triangles.len() * 4);
    for &[a, b, c] in &mesh.triangles {
        let (ab, bc, ca) = (midpoint(a, b, &mut vertices), midpoint(b, c, &mut vertices), midpoint(c, a, &mut vertices));
        triangles.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
    }
    TriMesh { vertices, triangles }
}

/// The mesh without the triangles whose centres lie in its lowest 2 % along z.
fn opened(mesh: &TriMesh) -> TriMesh {
    let (lo, hi) = mesh.bounds();
    let cut = lo[2] + 0.02 * (hi[2] - lo[2]);
    let triangles = mesh.triangles.iter().copied().filter(|t| t.iter().map(|&i| mesh.vertices[i as usize][2]).sum::<f64>() / 3.0 > cut).collect();
    TriMesh { vertices: mesh.vertices.clone(), triangles }
}

fn write_stl(mesh: &TriMesh, path: &Path) {
    let mut bytes = vec![0u8; 80];
    bytes.extend((mesh.triangles.len() as u32).to_le_bytes());
    for t in &mesh.triangles {
        bytes.extend([0f32; 3].iter().flat_map(|c| c.to_le_bytes()));
        for &i in t {
            bytes.extend(mesh.vertices[i as usize].iter().flat_map(|&c| (c as f32).to_le_bytes()));
        }
        bytes.extend([0u8; 2]);
    }
    std::fs::write(path, bytes).expect("scratch STL written");
}

/// Least-squares slope of log seconds on log triangles for stage `k`.
fn exponent(rows: &[(f64, [f64; 5])], k: usize) -> f64 {
    let points: Vec<(f64, f64)> = rows.iter().map(|(n, s)| (n.ln(), s[k].max(1e-6).ln())).collect();
    let count = points.len() as f64;
    let (mx, my) = (points.iter().map(|p| p.0).sum::<f64>() / count, points.iter().map(|p| p.1).sum::<f64>() / count);
    let (sxy, sxx) = points.iter().fold((0.0, 0.0), |(sxy, sxx), (x, y)| (sxy + (x - mx) * (y - my), sxx + (x - mx) * (x - mx)));
    if sxx > 0.0 { sxy / sxx } else { f64::NAN }
}

fn max_triangles() -> usize {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == "--max-triangles")
        .and_then(|i| args.get(i + 1))
        .map(|n| n.parse().expect("--max-triangles takes a number"))
        .unwrap_or(100_000)
}

fn bench_meshes() -> Vec<(String, PathBuf, f64)> {
    let root = std::env::var_os("MJGRASP_ACRONYM").map(PathBuf::from).unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/acronym"));
    // ACRONYM's meshes are in their own units: the scale is the grasp file's (its name's tail).
    let mut meshes: Vec<(String, PathBuf, f64)> = [
        ("mug 10f6", "meshes/Mug/10f6e09036350e92b3f21f1137c3c347.obj", 0.0002682457830986903),
        ("bottle 20b7", "meshes/Bottle/20b7adb178ea2c71d8892a9c05c4aa0e.obj", 0.016952118197404522),
    ]
    .into_iter()
    .map(|(name, file, scale)| (name.to_string(), root.join(file), scale))
    .filter(|(_, path, _)| path.is_file())
    .collect();
    for extra in std::env::var("MJGRASP_BENCH_MESHES").unwrap_or_default().split(':').filter(|p| !p.is_empty()) {
        let path = PathBuf::from(extra);
        meshes.push((path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(), path, 1.0));
    }
    meshes
}
