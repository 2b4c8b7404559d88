//! `--method auto`: `Method::auto` chooses the method and its setting for the run's height map,
//! depth scale and view before anything else is set up; the choice then renders as if its
//! method and flags had been given, and `auto.json` says what was chosen and why.

use anyhow::{Context, Result};
use depthrelief::bake::methods::auto::{AutoCost, AutoMethodBudget, MethodChoice};
use depthrelief::bake::methods::{DataSettings, Method, MethodData, MethodSettings};
use depthrelief::bake::scene::SceneKind;
use serde_json::json;

use crate::{Args, SceneChoice};

/// Chooses for `args` (its height map, depth scale, scene and view `theta`) within `budget`
/// wrong surface, fitting the cost to the GPU unless `--cpu` (or no adapter), and sets
/// `args.method` and the method flags to the choice.
///
/// # Errors
/// The height map cannot be loaded, the baked data cannot be built, nothing meets the budget.
pub(crate) fn resolve(args: &mut Args, theta: f32) -> Result<MethodChoice> {
    let field = args.height.load(args.depth_input)?;
    let mut budget = AutoMethodBudget::default().with_max_wrong_share(args.auto_budget);
    // The plane and the sphere are sampled as themselves at the run's view; a mesh shows many
    // view angles at once, sampled as planes.
    match args.scene {
        SceneChoice::Plane => budget = budget.with_thetas(&[theta]),
        SceneChoice::Sphere => {
            budget = budget.with_thetas(&[theta]);
            budget.scene = SceneKind::Sphere;
        }
        _ => budget.views_at_once = true,
    }
    eprintln!(
        "auto: baking what the {} candidate methods read ...",
        budget.methods.len()
    );
    let data = MethodData::build_for(
        budget.methods.iter().copied(),
        &field,
        &DataSettings::new(args.depth_scale),
    )
    .context("auto: the candidates' baked data")?;
    let cost = if args.cpu {
        AutoCost::fetches()
    } else {
        match depthrelief::render::GpuContext::new_headless() {
            Ok(ctx) => {
                eprintln!("auto: fitting the cost to {} ...", ctx.adapter_info().name);
                // Fitted on the plane for a plane (or the ground), on the sphere for a curved
                // mesh.
                let kind = match args.scene.analytic() {
                    Some(SceneKind::Plane | SceneKind::Ground) => SceneKind::Plane,
                    _ => SceneKind::Sphere,
                };
                depthrelief_tools::auto_cost::calibrate(
                    &ctx,
                    &field,
                    &data,
                    &budget.methods,
                    kind,
                    3,
                )
                .context("auto: fitting the cost")?
            }
            Err(e) => {
                eprintln!("auto: {e}; choosing by charged fetches");
                AutoCost::fetches()
            }
        }
    };
    let choice = Method::auto(&field, &data, &budget, &cost).context("--method auto")?;
    eprintln!("auto: {} ({:.1} s)", choice.reason, choice.seconds);
    set_flags(args, &choice.method);
    Ok(choice)
}

/// The method flags of `args` set to `method`'s parameters.
fn set_flags(args: &mut Args, method: &Method) {
    let s = MethodSettings::of(method);
    args.method = method.id();
    args.linear = s.linear;
    args.binary = s.binary;
    args.layers = s.layers as u32;
    args.grid_aligned = s.grid_aligned;
    args.start = s.start_filter;
    args.max_iterations = s.max_iterations;
    args.cone_steps = s.cone_steps;
    args.no_min_step = !s.min_step;
}

/// `auto.json`: the choice, its reason and every candidate's figures.
pub(crate) fn report(choice: &MethodChoice) -> Result<Vec<u8>> {
    let candidates: Vec<_> = choice
        .candidates
        .iter()
        .map(|c| {
            json!({
                "method": c.method.name(),
                "setting": c.method.setting_label(),
                "worst_wrong_share": c.worst_wrong_share,
                "wrong_share": c.wrong_share,
                "mean_fetches": c.mean_fetches,
                "charged_8": c.charged_8,
                "charged_32": c.charged_32,
                "cost": c.cost,
                "within_budget": c.within_budget,
            })
        })
        .collect();
    let v = json!({
        "method": choice.method.name(),
        "setting": choice.method.setting_label(),
        "reason": choice.reason,
        "max_wrong_share": choice.budget.max_wrong_share,
        "safety": choice.budget.safety,
        "theta_deg": choice.budget.theta_deg,
        "cost_unit": choice.cost_unit,
        "views": choice.views,
        "rays": choice.rays,
        "seconds": choice.seconds,
        "candidates": candidates,
    });
    let mut bytes = serde_json::to_vec_pretty(&v).context("encoding auto.json")?;
    bytes.push(b'\n');
    Ok(bytes)
}
