//! The code the command-line tools of depthrelief share: the binaries `render`, `bake`,
//! `compare` and `start_bound` (`src/bin/`), the example `tradeoff` (`examples/tradeoff`) and
//! the root package's `viewer` example all parse their common flags with [`args`]; the
//! comparison and the sweep measure the same [`scenes`], the comparison and the `horizon` tool
//! the same [`ground`] figures; every GPU timing loop is
//! [`timing::alternated`]; `Method::auto`'s cost is fitted to a GPU by [`auto_cost`]. The methods and their ladders come from the method registry
//! (`depthrelief::bake::methods::REGISTRY`). See `README.md` for the tools and how to run them.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod args;
pub mod auto_cost;
pub mod ground;
pub mod scenes;
pub mod timing;

use std::path::Path;

/// The repository's root, two levels above this crate's manifest: where `assets/` is, for the
/// tools that load the repository's own height maps whatever directory they run in.
pub fn repo_root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .and_then(Path::parent)
        .expect("crates/depthrelief-tools lies two levels under the repository's root")
}
