//! Bakes the depth maps of a height map and reports the time (the file format comes next).
use anyhow::Result;
use depthrelief::bake::{builtin::Builtin, Bake};
use std::time::Instant;

fn main() -> Result<()> {
    let size: u32 = std::env::args()
        .nth(1)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(512);
    let field = Builtin::Pyramids.build(size);
    let t = Instant::now();
    let set = Bake::new(0.1).oversample(size.max(32)).build(&field)?;
    println!(
        "{} layers {} bytes in {:.2} s",
        set.layers(),
        set.byte_size(),
        t.elapsed().as_secs_f64()
    );
    Ok(())
}
