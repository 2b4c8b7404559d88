use depthrelief::bake::builtin::Builtin;
use depthrelief::bake::load::{load, Convention};
use depthrelief::bake::methods::*;
use depthrelief::bake::metrics::pixel_error;
use depthrelief::bake::{Bake, ViewRay};
use glam::{Vec2, Vec3};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let map = &args[1];
    let ds: f32 = args[2].parse().unwrap();
    let field = if map == "pyr" { Builtin::Pyramids.build(256) } else { load(std::path::Path::new(map), Convention::Height).unwrap() };
    let t = std::time::Instant::now();
    let set = Bake::new(ds).build(&field).unwrap();
    eprintln!("bake {:.1}s", t.elapsed().as_secs_f32());
    for theta in [0.0f32, 30.0, 45.0, 60.0, 70.0, 80.0, 85.0] {
        let mut tot = [0u64; 3];
        let mut wrong = [0u64; 3];
        let n = 20000;
        let mut s = 12345u64;
        let mut rnd = || { s ^= s << 13; s ^= s >> 7; s ^= s << 17; (s % 1_000_000) as f32 / 1e6 };
        for _ in 0..n {
            let phi = rnd() * 6.2831;
            let th = theta.to_radians();
            let v = Vec3::new(th.sin() * phi.cos(), th.sin() * phi.sin(), -th.cos());
            let ray = ViewRay::from_tangent(Vec2::new(rnd(), rnd()), v, ds);
            let ms = [Method::Relief(ReliefParams::default()), Method::DepthMap(DepthMapParams::default()), Method::Pom(PomParams{max_layers: 32.0})];
            for (k, m) in ms.iter().enumerate() {
                let tr = Tracer::new(&field, ds, *m, Some(&set)).unwrap().trace(&ray);
                tot[k] += tr.height_fetches as u64;
                if pixel_error(&field, &ray, tr.hit_d).wrong_surface() { wrong[k] += 1; }
            }
        }
        println!("θ={theta:4}: relief {:.2} ({:.2}% wrong)  depthmap {:.2} ({:.2}% wrong) ratio {:.3}  pom32 {:.2} ({:.2}%)", tot[0] as f64 / n as f64, wrong[0] as f64 / n as f64 * 100.0, tot[1] as f64 / n as f64, wrong[1] as f64 / n as f64 * 100.0, tot[1] as f64 / tot[0] as f64, tot[2] as f64 / n as f64, wrong[2] as f64 / n as f64 * 100.0);
    }
}
