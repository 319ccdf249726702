//! Convex decomposition: the parts an object collides with, and how far they are from its surface.
//!
//! MuJoCo collides a mesh geom through its convex hull, so a concave object (a mug's cavity, a
//! bowl) needs several parts. Backends: V-HACD ([`vhacd`], parry3d-f64), plane cuts ([`cuts`])
//! and CoACD ([`coacd`], its C library); or parts given as files ([`hull_files`]). A [`Decomposer`] runs the backend —
//! in a child process when asked ([`child`]), so that an abort inside C++ or a runaway allocation
//! costs one object and its memory is returned when the child ends — measures the parts' surface
//! error ([`crate::geometry::surface_error`]) and keeps both in the hull cache
//! ([`crate::geometry::cache`]; key: SHA-256 of the mesh's bytes, the backend and its settings).

pub mod child;
pub mod coacd;
pub mod cuts;
pub mod hull_files;
pub mod vhacd;

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use crate::geometry::cache::HullCache;
use crate::geometry::mesh::TriMesh;
use crate::geometry::surface_error::{SurfaceError, surface_error};
use crate::notice::{self, Stage};

pub use coacd::{CoacdParams, Preprocess};
pub use cuts::CutsParams;
pub use vhacd::VhacdParams;

/// Where an object's parts come from, recorded in every report.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(tag = "backend", rename_all = "lowercase")]
pub enum DecompositionParams {
    Vhacd(VhacdParams),
    Coacd(CoacdParams),
    Cuts(CutsParams),
    /// V-HACD, and CoACD for an object whose V-HACD parts miss the error target and whose CoACD parts are closer.
    Auto(AutoParams),
    /// Parts read from `DIR/<object>/` (`mjgrasp hulls` writes them; another tool may).
    Given {
        dir: PathBuf,
    },
}

/// `auto`: the parts of V-HACD when their excess p95 (docs/geometry.md) is within the target,
/// else whichever of V-HACD's and CoACD's has the lower excess p95 — never CoACD's when they are
/// worse. On the dev set, targets from 2.5 to 3.5 mm made the same choice.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default)]
pub struct AutoParams {
    pub target_excess_p95_mm: f64,
    pub vhacd: VhacdParams,
    pub coacd: CoacdParams,
}

impl Default for AutoParams {
    fn default() -> Self {
        AutoParams { target_excess_p95_mm: 3.0, vhacd: VhacdParams::default(), coacd: CoacdParams::default() }
    }
}

impl Default for DecompositionParams {
    /// Plane cuts: on the 150 calibration objects their parts stick out less than `auto`'s
    /// (excess p95 1.23 mm on average against 1.87) at 2 s per object where `auto`'s CoACD takes
    /// minutes, and `acronym` v6 and v7 are calibrated on them (docs/geometry.md, docs/protocol.md).
    fn default() -> Self {
        DecompositionParams::Cuts(CutsParams::default())
    }
}

/// Reads the settings as reports write them, and as mjgrasp 0.1 wrote them (V-HACD's keys alone).
pub fn deserialize_compat<'de, D: serde::Deserializer<'de>>(deserializer: D) -> Result<DecompositionParams, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Written {
        Tagged(DecompositionParams),
        Vhacd01 { resolution: u32, concavity: f64, max_hulls: u32 },
    }
    Ok(match Written::deserialize(deserializer)? {
        Written::Tagged(params) => params,
        Written::Vhacd01 { resolution, concavity, max_hulls } => DecompositionParams::Vhacd(VhacdParams { resolution, concavity, max_hulls }),
    })
}

/// A setting out of its range: the key's path in the settings' JSON, its value, the rule.
pub type OutOfRange = (String, String, &'static str);

impl DecompositionParams {
    /// Every value within what its backend accepts.
    pub fn check(&self) -> Result<(), OutOfRange> {
        match self {
            DecompositionParams::Vhacd(v) => v.check(""),
            DecompositionParams::Coacd(c) => c.check(""),
            DecompositionParams::Cuts(c) => c.check(""),
            DecompositionParams::Auto(a) => {
                if !(a.target_excess_p95_mm.is_finite() && a.target_excess_p95_mm > 0.0) {
                    return Err(("target_excess_p95_mm".into(), a.target_excess_p95_mm.to_string(), "must be a positive number of mm"));
                }
                a.vhacd.check("vhacd.")?;
                a.coacd.check("coacd.")
            }
            DecompositionParams::Given { .. } => Ok(()),
        }
    }

    pub fn backend(&self) -> &'static str {
        match self {
            DecompositionParams::Vhacd(_) => "vhacd",
            DecompositionParams::Coacd(_) => "coacd",
            DecompositionParams::Cuts(_) => "cuts",
            DecompositionParams::Auto(_) => "auto",
            DecompositionParams::Given { .. } => "given",
        }
    }
}

/// Convex parts of one object: each a point list whose convex hull is the part (MuJoCo builds it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decomposition {
    pub hulls: Vec<Vec<[f64; 3]>>,
}

impl Decomposition {
    /// Sum of the parts' volumes (they overlap, so this bounds the union from above).
    pub fn hull_volume(&self) -> f64 {
        self.hulls.iter().map(|h| hull_volume(h)).sum()
    }

    /// SHA-256 of the parts' vertex coordinates in order, part by part, as 16 hex digits.
    pub fn content_hash(&self) -> String {
        use sha2::{Digest, Sha256};
        let mut hasher = Sha256::new();
        for hull in &self.hulls {
            hasher.update((hull.len() as u64).to_le_bytes());
            for coordinate in hull.iter().flatten() {
                hasher.update(coordinate.to_le_bytes());
            }
        }
        hasher.finalize()[..8].iter().map(|b| format!("{b:02x}")).collect()
    }
}

/// An object's parts with their measured surface error.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Parts {
    pub hulls: Decomposition,
    pub error: SurfaceError,
}

/// Where a backend runs.
#[derive(Debug, Clone, PartialEq)]
pub enum Isolation {
    /// In this process (libraries, tests; a C++ abort would end it).
    InProcess,
    /// In a child process: `PROGRAM ARGS… decompose-worker …` (the mjgrasp binary itself; or
    /// `python -m mjgrasp._worker` for the Python package).
    ChildProcess { program: PathBuf, args: Vec<String> },
}

impl Decomposed {
    fn candidate(&self) -> Candidate {
        Candidate { backend: self.backend.into(), excess_p95_mm: Some(self.parts.error.excess.p95_mm), failed: None }
    }
}

/// Makes, measures and caches the parts of objects with one setting.
pub struct Decomposer {
    pub params: DecompositionParams,
    pub isolation: Isolation,
    pub cache: HullCache,
    /// The run's cores, lent to its decompositions ([`CoreLender`]).
    cores: CoreLender,
}

/// Threads for a child's backend (CoACD's OpenMP, the cuts' rayon): the run's cores that no other
/// decomposition of the run holds when it starts, at least one. A run's last objects often
/// decompose alone while the other workers have nothing left to simulate; neither backend's
/// parts depend on its thread count (docs/geometry.md).
#[derive(Debug)]
pub struct CoreLender {
    cores: usize,
    held: AtomicUsize,
}

impl CoreLender {
    pub fn new(cores: usize) -> Self {
        CoreLender { cores: cores.max(1), held: AtomicUsize::new(0) }
    }

    /// The threads a decomposition starting now may use, until the loan is dropped.
    fn lend(&self) -> CoreLoan<'_> {
        let mut threads = 1;
        let _ = self.held.fetch_update(Ordering::SeqCst, Ordering::SeqCst, |held| {
            threads = self.cores.saturating_sub(held).max(1);
            Some(held + threads)
        });
        CoreLoan { lender: self, threads }
    }
}

struct CoreLoan<'a> {
    lender: &'a CoreLender,
    threads: usize,
}

impl Drop for CoreLoan<'_> {
    fn drop(&mut self) {
        self.lender.held.fetch_sub(self.threads, Ordering::SeqCst);
    }
}

/// One backend's outcome on a mesh, and the cache entry it was read from, if it was.
struct Attempt {
    made: Made,
    read_from: Option<PathBuf>,
    backend: &'static str,
}

impl Attempt {
    fn decomposed(self) -> Result<Decomposed> {
        match (self.made, self.read_from) {
            (Ok(parts), read_from) => Ok(Decomposed { parts, cached: read_from.is_some(), backend: self.backend, tried: Vec::new() }),
            (Err(why), Some(entry)) => bail!("{why} (kept in the cache as {}; remove it to try again)", entry.display()),
            (Err(why), None) => bail!(why),
        }
    }
}

/// An object's parts, whether they came from the cache, and the backend that made them.
pub struct Decomposed {
    pub parts: Parts,
    pub cached: bool,
    pub backend: &'static str,
    /// `auto`: every backend it measured, with its parts' excess p95 (mm), in the order tried.
    pub tried: Vec<Candidate>,
}

/// A backend `auto` tried: its parts' excess p95, or why it failed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    pub backend: String,
    pub excess_p95_mm: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failed: Option<String>,
}

impl Decomposer {
    /// A decomposer whose children may use the run's `cores`.
    pub fn new(params: DecompositionParams, isolation: Isolation, cache: HullCache, cores: usize) -> Self {
        Decomposer { params, isolation, cache, cores: CoreLender::new(cores) }
    }

    /// The parts of `mesh` (object `name`).
    pub fn parts(&self, mesh: &TriMesh, name: &str) -> Result<Decomposed> {
        match &self.params {
            DecompositionParams::Given { dir } => {
                let hulls = hull_files::read_parts(&dir.join(name))?;
                Ok(Decomposed { parts: Parts { error: surface_error(mesh, &hulls.hulls), hulls }, cached: false, backend: "given", tried: Vec::new() })
            }
            DecompositionParams::Auto(auto) => {
                let coacd_params = DecompositionParams::Coacd(auto.coacd.clone());
                let vhacd = self.attempt(mesh, name, &DecompositionParams::Vhacd(auto.vhacd.clone()));
                let vhacd_cached = vhacd.as_ref().is_ok_and(|attempt| attempt.read_from.is_some());
                let vhacd = match vhacd.and_then(Attempt::decomposed) {
                    Ok(vhacd) => vhacd,
                    // One backend failing on a mesh (parry's hull on some scales) leaves the other.
                    Err(e) => {
                        let coacd = self.computed(mesh, name, &coacd_params).with_context(|| format!("V-HACD failed ({e:#}), and CoACD"))?;
                        let failed = Candidate { backend: "vhacd".into(), excess_p95_mm: None, failed: Some(format!("{e:#}")) };
                        return Ok(Decomposed { tried: vec![failed, coacd.candidate()], cached: vhacd_cached && coacd.cached, ..coacd });
                    }
                };
                let mut tried = vec![vhacd.candidate()];
                if vhacd.parts.error.excess.p95_mm <= auto.target_excess_p95_mm {
                    return Ok(Decomposed { tried, ..vhacd });
                }
                let coacd = self.computed(mesh, name, &coacd_params)?;
                tried.push(coacd.candidate());
                let cached = vhacd.cached && coacd.cached;
                let better = if coacd.parts.error.excess.p95_mm < vhacd.parts.error.excess.p95_mm { coacd } else { vhacd };
                Ok(Decomposed { tried, cached, ..better })
            }
            params => self.computed(mesh, name, params),
        }
    }

    /// A backend's parts, from the cache or computed and stored.
    fn computed(&self, mesh: &TriMesh, name: &str, params: &DecompositionParams) -> Result<Decomposed> {
        self.attempt(mesh, name, params)?.decomposed()
    }

    /// A backend's outcome, from the cache or computed (and then stored) — once per cache: while
    /// another process computes the same entry, this one waits for it and reads it. A backend's
    /// failure is stored too, so that `auto` does not pay for it again on every run. `Err`: the
    /// backend's child did not answer (killed, crashed), which is not stored.
    fn attempt(&self, mesh: &TriMesh, name: &str, params: &DecompositionParams) -> Result<Attempt> {
        let key = cache_key(mesh, params);
        let from_cache = |made| Attempt { made, read_from: self.cache.entry_path(&key), backend: params.backend() };
        if let Some(made) = self.cached_entry(&key, params) {
            return Ok(from_cache(made));
        }
        let _lock = self.cache.lock(&key, name);
        if let Some(made) = self.cached_entry(&key, params) {
            return Ok(from_cache(made));
        }
        let stage = Stage::start(name, &format!("decomposing with {} ({} triangles)", params.backend(), notice::count(mesh.triangles.len())));
        let made = match &self.isolation {
            Isolation::InProcess => {
                backend_available(params)?;
                decompose_and_measure(mesh, params).map_err(|e| format!("{e:#}"))
            }
            Isolation::ChildProcess { program, args } => {
                let loan = self.cores.lend();
                child::decompose(program, args, mesh, params, loan.threads)?
            }
        };
        stage.done(&match &made {
            Ok(parts) => format!("decomposed into {}", crate::notice::plural(parts.hulls.hulls.len(), "part")),
            Err(_) => "decomposition failed".to_string(),
        });
        let stored = match &made {
            Ok(parts) => Stored::Parts(parts.clone()),
            Err(why) => Stored::Failed { failed: why.clone(), mjgrasp: crate::VERSION.into() },
        };
        let entry = CacheEntry { format: ENTRY_FORMAT.into(), params: params.clone(), stored };
        self.cache.write(&key, &serde_json::to_vec(&entry)?);
        Ok(Attempt { made, read_from: None, backend: params.backend() })
    }

    /// The cache's entry for `key`, when it holds a valid one for `params`.
    fn cached_entry(&self, key: &str, params: &DecompositionParams) -> Option<Made> {
        let bytes = self.cache.read(key)?;
        cached(&bytes, params).map_err(|problem| self.cache.report_invalid(key, &problem)).ok()?
    }
}

/// What a backend needs from its environment (CoACD's library): checked before it runs, so that a
/// missing library fails the attempt instead of being cached as the mesh's failure.
pub fn backend_available(params: &DecompositionParams) -> Result<()> {
    match params {
        DecompositionParams::Coacd(_) => coacd::library().map(drop),
        _ => Ok(()),
    }
}

/// Runs the backend in this process and measures its parts.
pub fn decompose_and_measure(mesh: &TriMesh, params: &DecompositionParams) -> Result<Parts> {
    let hulls = match params {
        DecompositionParams::Vhacd(p) => vhacd::decompose(mesh, p)?,
        DecompositionParams::Coacd(p) => coacd::decompose(mesh, p)?,
        DecompositionParams::Cuts(p) => cuts::decompose(mesh, p)?,
        DecompositionParams::Auto(_) => bail!("auto chooses between backends; it is not one"),
        DecompositionParams::Given { dir } => bail!("parts given in {} are read, not computed", dir.display()),
    };
    let hulls: Vec<Vec<[f64; 3]>> = hulls.into_iter().filter(|h| h.len() >= 4 && hull_volume(h) > 1e-12).collect();
    if hulls.is_empty() {
        bail!("convex decomposition produced no solid part");
    }
    let hulls = Decomposition { hulls };
    Ok(Parts { error: surface_error(mesh, &hulls.hulls), hulls })
}

/// The layout of a cache entry; entries of another layout are decomposed again.
const ENTRY_FORMAT: &str = "mjgrasp.hulls/3";

/// A backend's outcome on one mesh: its parts, or why it made none (an error it returned or a
/// panic; a killed or crashed child is not an outcome, only a failed attempt).
pub type Made = Result<Parts, String>;

#[derive(Serialize, Deserialize)]
struct CacheEntry {
    format: String,
    params: DecompositionParams,
    #[serde(flatten)]
    stored: Stored,
}

#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum Stored {
    Parts(Parts),
    /// `mjgrasp`: the version that failed; another version tries again (its backend may differ).
    Failed {
        failed: String,
        mjgrasp: String,
    },
}

/// The outcome a cache entry holds, checked: the right layout and settings, solid finite parts.
/// `None`: a failure that another mjgrasp version recorded.
fn cached(bytes: &[u8], params: &DecompositionParams) -> Result<Option<Made>, String> {
    let entry: CacheEntry = serde_json::from_slice(bytes).map_err(|e| format!("not a hull entry: {e}"))?;
    if entry.format != ENTRY_FORMAT || &entry.params != params {
        return Err(format!("an entry of layout {} with other settings", entry.format));
    }
    match entry.stored {
        Stored::Parts(parts) => check_parts(&parts.hulls.hulls).map(|()| Some(Ok(parts))),
        Stored::Failed { failed, mjgrasp } => Ok((mjgrasp == crate::VERSION).then_some(Err(failed))),
    }
}

/// Parts MuJoCo can build: at least one, each of four or more finite points.
pub fn check_parts(hulls: &[Vec<[f64; 3]>]) -> Result<(), String> {
    if hulls.is_empty() {
        return Err("no parts".into());
    }
    match hulls.iter().position(|h| h.len() < 4 || h.iter().flatten().any(|c| !c.is_finite())) {
        Some(k) => Err(format!("part {k} has fewer than 4 points or non-finite ones")),
        None => Ok(()),
    }
}

fn cache_key(mesh: &TriMesh, params: &DecompositionParams) -> String {
    // A backend whose parts change for the same settings gets a new tag: the cuts' second
    // revision (0.7) merges parts and rejects hulls that drop points; the third (0.11) seeds each
    // piece's samples from its hull; the fourth (0.12) judges an open mesh's inside by its
    // pseudo-normals away from its holes. A watertight mesh's parts did not change in the fourth,
    // so they keep the third's entries.
    let tag: &[u8] = match params {
        DecompositionParams::Cuts(_) if mesh.is_watertight() => b"mjgrasp-hulls-v3-cuts3",
        DecompositionParams::Cuts(_) => b"mjgrasp-hulls-v3-cuts4",
        _ => b"mjgrasp-hulls-v3",
    };
    mesh.digest(tag, &serde_json::to_vec(params).expect("params serialise"))
}

pub fn hull_volume(points: &[[f64; 3]]) -> f64 {
    crate::geometry::mass::mesh_mass_properties(&TriMesh::convex_hull(points), 1.0).map(|(v, _)| v).unwrap_or(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::surface_error::Distances;

    #[test]
    fn auto_takes_coacd_where_v_hacd_fails() {
        let mesh = crate::demo::shapes::box_mesh(0.1, 0.1, 0.1);
        let auto = AutoParams::default();
        let dir = tempfile::tempdir().unwrap();
        let cache = HullCache::new(Some(dir.path().join("cache")));
        store(&cache, &mesh, DecompositionParams::Coacd(auto.coacd.clone()), 2.0);
        // Every computation fails: V-HACD's (not cached) reaches the worker, CoACD's is cached.
        let program = child::tests::script(dir.path(), "echo 'hull: unfinished work' >&2; exit 101");
        let isolation = Isolation::ChildProcess { program, args: Vec::new() };
        let decomposer = Decomposer::new(DecompositionParams::Auto(auto.clone()), isolation, cache, 1);
        let got = decomposer.parts(&mesh, "box").unwrap();
        assert_eq!((got.backend, got.tried.len()), ("coacd", 2));
        assert_eq!((got.tried[0].excess_p95_mm, got.tried[1].excess_p95_mm), (None, Some(2.0)));
        assert!(got.tried[0].failed.as_deref().is_some_and(|why| why.contains("unfinished work")), "{:?}", got.tried[0]);
        let lonely = Decomposer::new(DecompositionParams::Auto(auto), decomposer.isolation.clone(), HullCache::new(None), 1);
        let e = format!("{:#}", lonely.parts(&mesh, "box").err().unwrap());
        assert!(e.starts_with("V-HACD failed (") && e.contains("), and CoACD: "), "{e}");
    }

    #[test]
    fn a_decomposition_gets_the_cores_no_other_one_holds() {
        let lender = CoreLender::new(3);
        let first = lender.lend();
        let second = lender.lend();
        let third = lender.lend();
        let fourth = lender.lend();
        assert_eq!([first.threads, second.threads, third.threads, fourth.threads], [3, 1, 1, 1]);
        drop((first, second));
        assert_eq!(lender.lend().threads, 1, "two of the three cores are still lent");
        drop((third, fourth));
        assert_eq!(lender.lend().threads, 3, "returned loans free their cores");
    }

    /// Stores parts for `params` whose excess p95 is `p95` mm, so the decomposer reads them.
    fn store(cache: &HullCache, mesh: &TriMesh, params: DecompositionParams, p95: f64) {
        let distances = |p95_mm| Distances { p50_mm: 0.0, p95_mm, max_mm: p95_mm, beyond_1mm: 0.0 };
        let cube = (0..8).map(|i| [i & 1, (i >> 1) & 1, (i >> 2) & 1].map(|b| 0.1 * b as f64)).collect();
        let error = SurfaceError { excess: distances(p95), missing: distances(0.0), samples: 100, watertight: true };
        let stored = Stored::Parts(Parts { hulls: Decomposition { hulls: vec![cube] }, error });
        let entry = CacheEntry { format: ENTRY_FORMAT.into(), params: params.clone(), stored };
        cache.write(&cache_key(mesh, &params), &serde_json::to_vec(&entry).unwrap());
    }

    #[test]
    fn auto_takes_coacd_only_where_its_parts_are_closer_to_the_surface() {
        let mesh = crate::demo::shapes::box_mesh(0.1, 0.1, 0.1);
        let auto = AutoParams::default();
        for (vhacd, coacd, chosen, tried) in [(5.0, 12.0, "vhacd", 2), (5.0, 1.0, "coacd", 2), (2.0, 0.5, "vhacd", 1)] {
            let dir = tempfile::tempdir().unwrap();
            let cache = HullCache::new(Some(dir.path().to_path_buf()));
            store(&cache, &mesh, DecompositionParams::Vhacd(auto.vhacd.clone()), vhacd);
            store(&cache, &mesh, DecompositionParams::Coacd(auto.coacd.clone()), coacd);
            let decomposer = Decomposer::new(DecompositionParams::Auto(auto.clone()), Isolation::InProcess, cache, 1);
            let got = decomposer.parts(&mesh, "box").unwrap();
            assert_eq!((got.backend, got.tried.len(), got.cached), (chosen, tried, true), "V-HACD {vhacd} mm, CoACD {coacd} mm");
            assert_eq!(got.tried[0], Candidate { backend: "vhacd".into(), excess_p95_mm: Some(vhacd), failed: None });
        }
    }

    #[test]
    fn a_backend_failure_is_cached_and_a_dead_worker_is_not() {
        let mesh = crate::demo::shapes::box_mesh(0.1, 0.1, 0.1);
        let auto = AutoParams::default();
        let answers_failure =
            r#"while [ $# -gt 0 ]; do [ "$1" = --response ] && out=$2; shift; done; echo '{"failed": "vhacd panicked: unfinished work"}' > "$out""#;
        for (body, said, runs) in [(answers_failure, "unfinished work", 1), ("kill -KILL $$", "SIGKILL", 2)] {
            let dir = tempfile::tempdir().unwrap();
            let cache = HullCache::new(Some(dir.path().join("cache")));
            store(&cache, &mesh, DecompositionParams::Coacd(auto.coacd.clone()), 2.0);
            let count = dir.path().join("runs");
            let program = child::tests::script(dir.path(), &format!("echo run >> {}; {body}", count.display()));
            let decomposer = Decomposer::new(DecompositionParams::Auto(auto.clone()), Isolation::ChildProcess { program, args: Vec::new() }, cache, 1);
            let got: Vec<Decomposed> = (0..2).map(|_| decomposer.parts(&mesh, "box").unwrap()).collect();
            let why: Vec<&str> = got.iter().map(|g| g.tried[0].failed.as_deref().unwrap()).collect();
            assert_eq!(std::fs::read_to_string(&count).unwrap().lines().count(), runs, "{why:?}");
            assert!(why.iter().all(|w| w.contains(said)), "{why:?}");
            assert_eq!((why[1].contains("kept in the cache"), got[1].cached), (runs == 1, runs == 1), "{why:?}");
            assert!(!got[0].cached && got.iter().all(|g| g.backend == "coacd"));
        }
    }

    #[test]
    fn a_failure_another_version_recorded_is_tried_again() {
        let params = DecompositionParams::default();
        let entry = |mjgrasp: &str| {
            let stored = Stored::Failed { failed: "no solid part".into(), mjgrasp: mjgrasp.into() };
            serde_json::to_vec(&CacheEntry { format: ENTRY_FORMAT.into(), params: params.clone(), stored }).unwrap()
        };
        assert_eq!(cached(&entry(crate::VERSION), &params), Ok(Some(Err("no solid part".into()))));
        assert_eq!(cached(&entry("0.3.2"), &params), Ok(None));
    }
}
