//! Decomposition in a child process. The parent writes the request (mesh and settings) to a
//! temporary file, runs `PROGRAM decompose-worker --request IN --response OUT` and reads the parts
//! back. A child that aborts (C++ `abort`, a segfault), is killed, or fails costs this object only:
//! the error says how it ended, with the end of what it printed. A backend that returns an error
//! or panics is answered as a failure ([`Made`]'s `Err`): the same every time for that mesh and
//! setting, so the parent caches it, unlike a child that was killed. Its memory (V-HACD's voxels,
//! CoACD's remeshing) is returned when it exits. OpenMP (CoACD) and rayon (the cuts) inside it
//! run on the threads the run lends it ([`super::CoreLender`]), OpenMP's waiting passively so
//! that threads beyond the free cores do not spin against the workers that simulate.

use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;
use std::process::{Command, Stdio};

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use super::{DecompositionParams, Made, backend_available, check_parts, decompose_and_measure};
use crate::geometry::mesh::TriMesh;

#[derive(Serialize, Deserialize)]
struct Request {
    params: DecompositionParams,
    threads: usize,
    vertices: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
}

/// The worker's answer: the parts, or why the backend made none.
#[derive(Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
enum Response {
    Parts(super::Parts),
    Failed(String),
}

/// Decomposes and measures `mesh` in a child process running `program args…` on `threads` threads.
/// `Err`: the child itself failed (killed, crashed, unstartable); `Ok(Err)`: the backend failed.
pub fn decompose(program: &Path, args: &[String], mesh: &TriMesh, params: &DecompositionParams, threads: usize) -> Result<Made> {
    // Removed when dropped, whatever the worker did.
    let scratch = tempfile::Builder::new().prefix("mjgrasp-decompose-").tempdir().context("cannot create a folder for the decomposition worker")?;
    let (request, response) = (scratch.path().join("request.json"), scratch.path().join("response.json"));
    let body = Request { params: params.clone(), threads, vertices: mesh.vertices.clone(), triangles: mesh.triangles.clone() };
    std::fs::write(&request, serde_json::to_vec(&body)?).with_context(|| format!("{}: cannot write", request.display()))?;
    let mut command = Command::new(program);
    command.args(args).arg("decompose-worker").arg("--request").arg(&request).arg("--response").arg(&response);
    command.env("OMP_NUM_THREADS", threads.to_string()).env("OMP_WAIT_POLICY", "PASSIVE").stdin(Stdio::null());
    // A panic's message, not a backtrace, is what the end of its stderr should say.
    command.env("RUST_BACKTRACE", "0");
    // A worker dies with the thread that started it: a killed run leaves no decomposition
    // burning CPU for minutes (the workers' stdin and stdout are not enough: CoACD never reads).
    // SAFETY: prctl is async-signal-safe and touches only the child being set up.
    unsafe {
        command.pre_exec(|| {
            if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let output = command.output().with_context(|| format!("cannot start the decomposition worker {}", program.display()))?;
    if !output.status.success() {
        let how = match (output.status.code(), output.status.signal()) {
            (_, Some(signal)) => format!("died from signal {signal}{}", signal_name(signal)),
            (Some(code), None) => format!("failed (exit status {code})"),
            (None, None) => "ended abnormally".into(),
        };
        let said = tail(&output.stderr, 6);
        bail!("the {} decomposition worker {how}{}", params.backend(), if said.is_empty() { String::new() } else { format!(": {said}") });
    }
    let bytes = std::fs::read(&response).with_context(|| format!("the decomposition worker wrote no parts ({})", response.display()))?;
    match serde_json::from_slice(&bytes).context("the decomposition worker's parts are unreadable")? {
        Response::Parts(parts) => {
            check_parts(&parts.hulls.hulls).map_err(anyhow::Error::msg)?;
            Ok(Ok(parts))
        }
        Response::Failed(why) => Ok(Err(why)),
    }
}

/// The child's side (`mjgrasp decompose-worker`): reads a request, writes the parts or the
/// backend's failure (its error, or its panic's message: parry's hull panics on some meshes).
pub fn serve(request: &Path, response: &Path) -> Result<()> {
    let bytes = std::fs::read(request).with_context(|| format!("{}: cannot read", request.display()))?;
    let request: Request = serde_json::from_slice(&bytes).with_context(|| format!("{}: not a decomposition request", request.display()))?;
    let mesh = TriMesh { vertices: request.vertices, triangles: request.triangles };
    backend_available(&request.params)?;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(request.threads.max(1)).build().context("cannot start the decomposition's threads")?;
    let answer = match catch_unwind(AssertUnwindSafe(|| pool.install(|| decompose_and_measure(&mesh, &request.params)))) {
        Ok(Ok(parts)) => Response::Parts(parts),
        Ok(Err(e)) => Response::Failed(format!("{e:#}")),
        Err(panic) => Response::Failed(format!("{} panicked: {}", request.params.backend(), crate::panic::message(&panic))),
    };
    std::fs::write(response, serde_json::to_vec(&answer)?).with_context(|| format!("{}: cannot write", response.display()))
}

fn signal_name(signal: i32) -> &'static str {
    match signal {
        libc::SIGABRT => " (SIGABRT: an abort inside the backend)",
        libc::SIGSEGV => " (SIGSEGV: a crash inside the backend)",
        libc::SIGKILL => " (SIGKILL: killed, perhaps out of memory)",
        libc::SIGBUS => " (SIGBUS)",
        libc::SIGFPE => " (SIGFPE)",
        _ => "",
    }
}

/// The last `lines` non-empty lines of a child's output, joined.
fn tail(bytes: &[u8], lines: usize) -> String {
    let text = String::from_utf8_lossy(bytes);
    let kept: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    kept[kept.len().saturating_sub(lines)..].join(" | ")
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use std::path::PathBuf;

    /// A stand-in worker: a shell script running `body`.
    pub(in crate::geometry::decomposition) fn script(dir: &Path, body: &str) -> PathBuf {
        use std::os::unix::fs::PermissionsExt;
        let path = dir.join("worker.sh");
        std::fs::write(&path, format!("#!/bin/sh\n{body}\n")).unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
        path
    }

    fn tetrahedron() -> TriMesh {
        TriMesh {
            vertices: vec![[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.0, 0.05, 0.0], [0.0, 0.0, 0.05]],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        }
    }

    #[test]
    fn a_worker_that_aborts_or_fails_is_an_error_that_says_how() {
        let dir = tempfile::tempdir().unwrap();
        let params = DecompositionParams::default();
        let abort = script(dir.path(), "echo 'coacd: bad plane' >&2; kill -ABRT $$");
        let e = decompose(&abort, &[], &tetrahedron(), &params, 1).unwrap_err().to_string();
        assert!(e.contains("died from signal 6 (SIGABRT") && e.contains("coacd: bad plane"), "{e}");
        let fail = script(dir.path(), "exit 3");
        let e = decompose(&fail, &[], &tetrahedron(), &params, 1).unwrap_err().to_string();
        assert!(e.contains("failed (exit status 3)"), "{e}");
        let silent = script(dir.path(), "exit 0");
        let e = decompose(&silent, &[], &tetrahedron(), &params, 1).unwrap_err().to_string();
        assert!(e.contains("wrote no parts"), "{e}");
    }
}
