//! The `mjgrasp` binary: the command line ([`cli`]) over the library, with decompositions in
//! child processes of this very image. The command line lives here, not in the library, so that no
//! library type carries a parser's derive; the Python extension compiles the same `src/cli/` for
//! its `mjgrasp` command.

mod cli;

use std::path::PathBuf;
use std::process::ExitCode;

use mjgrasp::geometry::decomposition::Isolation;

/// On Linux `/proc/self/exe` runs this image even if the file was replaced since (a rebuild or an
/// upgrade during a long run).
fn own_image() -> PathBuf {
    let own = PathBuf::from("/proc/self/exe");
    if own.exists() { own } else { std::env::current_exe().unwrap_or_else(|_| PathBuf::from("mjgrasp")) }
}

fn main() -> ExitCode {
    let worker = Isolation::ChildProcess { program: own_image(), args: Vec::new() };
    ExitCode::from(cli::main(std::env::args_os(), &worker))
}
