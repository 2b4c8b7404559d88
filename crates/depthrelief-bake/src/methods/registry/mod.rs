//! The method registry: every method once, with its name, its parameters, the baked data it
//! reads, the labels of its two fetch counters and its GPU entry.
//!
//! Front ends (the renderer, the tools, the viewer, the benches, the Bevy plugin, the tests)
//! iterate [`MethodId::ALL`] and read [`MethodId::info`]; none of them lists the methods itself.
//! Adding a method means: its CPU file beside the others in [`crate::methods`], its WGSL twin in
//! `depthrelief-shaders`, a variant of [`Method`] and of [`MethodId`], and its row in
//! [`REGISTRY`] (plus a module under [`crate::baked`] if it reads new baked data).
//!
//! ```
//! use depthrelief_bake::methods::{Method, MethodId};
//!
//! let id: MethodId = "depthmap-exact".parse()?;
//! assert_eq!(id.to_string(), "depthmap-exact");
//! assert!(id.info().exact && id.info().reads.safe_starts);
//! let method: Method = "relief".parse()?;
//! assert_eq!(method, MethodId::Relief.default_method());
//! assert_eq!(MethodId::ALL.len(), 8);
//! # Ok::<(), depthrelief_bake::methods::UnknownMethod>(())
//! ```

use std::fmt;
use std::str::FromStr;

use thiserror::Error;

use super::{
    ConeParams, DepthMapExactParams, DepthMapParams, MaxMipParams, Method, PomParams, ReliefParams,
};
use crate::baked::ConeKind;

mod settings;
mod table;

pub use settings::MethodSettings;
pub use table::REGISTRY;

/// Which method, without its parameters: the registry's key.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum MethodId {
    /// Relief mapping: linear then binary search (Policarpo et al. 2005).
    Relief,
    /// Parallax occlusion mapping as Bevy ships it.
    Pom,
    /// The paper's method: depth-map start, then linear and binary search.
    DepthMap,
    /// Ours: safe start, then the min-pyramid walk with the exact leaf solve.
    DepthMapExact,
    /// Maximum-mipmap tracing through the min pyramid (Tevs et al. 2008).
    MaxMip,
    /// Cone step mapping over conservative cones (Dummer 2006).
    Cone,
    /// Relaxed cone stepping (Policarpo & Oliveira 2007).
    RelaxedCone,
    /// The exact ground-truth intersector (CPU only).
    Exact,
}

/// The baked data a method reads (each piece lives in [`crate::baked`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct BakedData {
    /// The paper's depth maps ([`crate::DepthMapSet`]).
    pub depth_maps: bool,
    /// The min pyramid of the cells ([`crate::baked::MinPyramid`]).
    pub pyramid: bool,
    /// The safe starts per direction cell ([`crate::baked::SafeStarts`]).
    pub safe_starts: bool,
    /// The cone map and its kind ([`crate::baked::ConeMap`]).
    pub cones: Option<ConeKind>,
}

impl BakedData {
    /// Nothing but the height field.
    pub const NONE: BakedData = BakedData {
        depth_maps: false,
        pyramid: false,
        safe_starts: false,
        cones: None,
    };

    /// Whether the method reads nothing but the height field.
    #[must_use]
    pub fn is_none(&self) -> bool {
        *self == Self::NONE
    }

    /// The names of the pieces, in the order of the fields (`"depth maps"`, `"min pyramid"`,
    /// `"safe starts"`, `"conservative cone map"` / `"relaxed cone map"`).
    #[must_use]
    pub fn names(&self) -> Vec<&'static str> {
        let mut out = Vec::new();
        if self.depth_maps {
            out.push("depth maps");
        }
        if self.pyramid {
            out.push("min pyramid");
        }
        if self.safe_starts {
            out.push("safe starts");
        }
        match self.cones {
            Some(ConeKind::Conservative) => out.push("conservative cone map"),
            Some(ConeKind::Relaxed) => out.push("relaxed cone map"),
            None => {}
        }
        out
    }
}

/// One parameter of a method: the field of its `*Params` and the command-line flag that sets
/// it in the tools.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Param {
    /// The field of the method's `*Params` struct (and of its WGSL twin).
    pub field: &'static str,
    /// The flag of the `render`, `compare` and `tradeoff` tools.
    pub flag: &'static str,
    /// What it does.
    pub doc: &'static str,
}

/// What the two counters of a [`super::Trace`] count for a method, each the noun that goes
/// before "fetches" in a label.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Counters {
    /// What `Trace::height_fetches` counts.
    pub height: &'static str,
    /// What `Trace::depthmap_fetches` counts (the baked data's fetches), `None` when the method
    /// reads no baked data through that counter (it is then always 0; the cone methods count
    /// each read of their cone texture, depth and ratio in one texel, as a height fetch).
    pub baked: Option<&'static str>,
}

/// How the GPU draws a method.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GpuEntry {
    /// The WGSL function an engine calls from its own shader, with the method's textures, the
    /// ray and one `MethodUniforms` (`method_*` in `method.wgsl` of `depthrelief-shaders`).
    pub entry: &'static str,
    /// The WGSL twin of the CPU trace (`trace_*`), which `entry` calls.
    pub function: &'static str,
    /// The WGSL file of `depthrelief-shaders` that holds `function`.
    pub file: &'static str,
    /// Whether the GPU draws a stand-in instead of the method itself: the exact intersector is
    /// drawn with a dense relief march (`reference_steps` linear, 16 binary).
    pub stand_in: bool,
}

/// The ladder of a method: the values of its cost parameter a comparison searches, cheapest
/// first, for the cheapest setting that meets an error budget (the other parameters at their
/// defaults).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Ladder {
    /// The [`MethodSettings`] field it sets (one of the method's [`Param::field`]s).
    pub param: &'static str,
    /// Its values, cheapest first.
    pub steps: &'static [u32],
}

/// Everything the front ends need to know of a method.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MethodInfo {
    /// The key.
    pub id: MethodId,
    /// The stable name (`--method`, file names, `stats.json`, the reports).
    pub name: &'static str,
    /// A short label for tables and charts.
    pub label: &'static str,
    /// One line: what it is.
    pub summary: &'static str,
    /// Whether its hit is the exact first hit of the bilinear surface at every view (up to its
    /// iteration cap).
    pub exact: bool,
    /// Whether it is one of this project's own methods (the paper's and ours), as opposed to a
    /// peer it is measured against.
    pub ours: bool,
    /// The baked data it reads.
    pub reads: BakedData,
    /// Its parameters.
    pub params: &'static [Param],
    /// What its counters count.
    pub counters: Counters,
    /// How the GPU draws it.
    pub gpu: GpuEntry,
    /// The settings a comparison searches (`None` for the exact intersector, the ground truth).
    pub ladder: Option<Ladder>,
    /// Its CPU module in [`crate::methods`].
    pub cpu_module: &'static str,
}

impl MethodId {
    /// Every method, in registry order.
    pub const ALL: [MethodId; 8] = [
        MethodId::Relief,
        MethodId::Pom,
        MethodId::DepthMap,
        MethodId::DepthMapExact,
        MethodId::MaxMip,
        MethodId::Cone,
        MethodId::RelaxedCone,
        MethodId::Exact,
    ];

    /// Its row of the registry.
    #[must_use]
    pub fn info(self) -> &'static MethodInfo {
        &REGISTRY[self as usize]
    }

    /// The stable name ([`MethodInfo::name`]).
    #[must_use]
    pub fn name(self) -> &'static str {
        self.info().name
    }

    /// Every stable name, in registry order.
    #[must_use]
    pub fn names() -> [&'static str; 8] {
        Self::ALL.map(MethodId::name)
    }

    /// The method of this id with its default parameters.
    #[must_use]
    pub fn default_method(self) -> Method {
        match self {
            MethodId::Relief => Method::Relief(ReliefParams::default()),
            MethodId::Pom => Method::Pom(PomParams::default()),
            MethodId::DepthMap => Method::DepthMap(DepthMapParams::default()),
            MethodId::DepthMapExact => Method::DepthMapExact(DepthMapExactParams::default()),
            MethodId::MaxMip => Method::MaxMip(MaxMipParams::default()),
            MethodId::Cone => Method::Cone(ConeParams::default()),
            MethodId::RelaxedCone => Method::RelaxedCone(ConeParams::default()),
            MethodId::Exact => Method::Exact,
        }
    }

    /// The method of this id with the parameters of `settings` it reads.
    #[must_use]
    pub fn with_settings(self, settings: &MethodSettings) -> Method {
        let s = settings;
        let cone = ConeParams {
            max_steps: s.cone_steps,
            binary: s.binary,
            min_step: s.min_step,
        };
        match self {
            MethodId::Relief => Method::Relief(ReliefParams {
                linear: s.linear,
                binary: s.binary,
            }),
            MethodId::Pom => Method::Pom(PomParams {
                max_layers: s.layers,
            }),
            MethodId::DepthMap => Method::DepthMap(DepthMapParams {
                linear: s.linear,
                binary: s.binary,
                polar_choice: s.polar_choice,
                grid_aligned: s.grid_aligned,
                start_filter: s.start_filter,
            }),
            MethodId::DepthMapExact => Method::DepthMapExact(DepthMapExactParams {
                max_iterations: s.max_iterations,
            }),
            MethodId::MaxMip => Method::MaxMip(MaxMipParams {
                max_iterations: s.max_iterations,
            }),
            MethodId::Cone => Method::Cone(cone),
            MethodId::RelaxedCone => Method::RelaxedCone(cone),
            MethodId::Exact => Method::Exact,
        }
    }

    /// The ladder of this method ([`MethodInfo::ladder`]) as methods, cheapest first: each step
    /// with `base`'s other parameters.
    #[must_use]
    pub fn ladder(self, base: &MethodSettings) -> Vec<Method> {
        let Some(ladder) = self.info().ladder else {
            return Vec::new();
        };
        ladder
            .steps
            .iter()
            .map(|&n| {
                let mut s = *base;
                s.set(ladder.param, n)
                    .expect("a registry ladder names a whole-number parameter");
                self.with_settings(&s)
            })
            .collect()
    }

    /// Every method the GPU draws itself, in registry order (all but the exact intersector,
    /// whose GPU stand-in is a dense march: [`GpuEntry::stand_in`]).
    #[must_use]
    pub fn gpu_methods() -> Vec<MethodId> {
        Self::ALL
            .into_iter()
            .filter(|m| !m.info().gpu.stand_in)
            .collect()
    }
}

impl Method {
    /// The method's registry key.
    #[must_use]
    pub fn id(&self) -> MethodId {
        match self {
            Method::Relief(_) => MethodId::Relief,
            Method::Pom(_) => MethodId::Pom,
            Method::DepthMap(_) => MethodId::DepthMap,
            Method::DepthMapExact(_) => MethodId::DepthMapExact,
            Method::MaxMip(_) => MethodId::MaxMip,
            Method::Cone(_) => MethodId::Cone,
            Method::RelaxedCone(_) => MethodId::RelaxedCone,
            Method::Exact => MethodId::Exact,
        }
    }

    /// Its row of the registry.
    #[must_use]
    pub fn info(&self) -> &'static MethodInfo {
        self.id().info()
    }
}

impl Method {
    /// A short label of the method's parameters for tables: `32+6` (linear + binary),
    /// `16 layers`, `cap 4096`, `15+6` (cone steps + binary), empty for the exact intersector.
    #[must_use]
    pub fn setting_label(&self) -> String {
        match self {
            Method::Relief(p) => format!("{}+{}", p.linear, p.binary),
            Method::Pom(p) => format!("{} layers", p.max_layers),
            Method::DepthMap(p) => format!("{}+{}", p.linear, p.binary),
            Method::DepthMapExact(p) => format!("cap {}", p.max_iterations),
            Method::MaxMip(p) => format!("cap {}", p.max_iterations),
            Method::Cone(p) | Method::RelaxedCone(p) => format!("{}+{}", p.max_steps, p.binary),
            Method::Exact => String::new(),
        }
    }
}

impl From<Method> for MethodId {
    fn from(method: Method) -> Self {
        method.id()
    }
}

impl fmt::Display for MethodId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is not in the registry.
#[derive(Clone, Debug, Error, PartialEq, Eq)]
#[error("unknown method '{name}' (known: {})", MethodId::names().join(", "))]
pub struct UnknownMethod {
    /// The name given.
    pub name: String,
}

impl FromStr for MethodId {
    type Err = UnknownMethod;

    /// A stable name ([`MethodInfo::name`]), ASCII case-insensitive; `_` reads as `-`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let wanted = s.trim().to_ascii_lowercase().replace('_', "-");
        Self::ALL
            .into_iter()
            .find(|m| m.name() == wanted)
            .ok_or_else(|| UnknownMethod { name: s.to_owned() })
    }
}

impl FromStr for Method {
    type Err = UnknownMethod;

    /// The method of that name with its default parameters.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        s.parse::<MethodId>().map(MethodId::default_method)
    }
}

impl fmt::Display for Method {
    /// The method's stable name (its parameters are not printed).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn registry_rows_follow_all() {
        for (i, id) in MethodId::ALL.into_iter().enumerate() {
            assert_eq!(REGISTRY[i].id, id, "row {i}");
            assert_eq!(id as usize, i);
            assert_eq!(id.default_method().id(), id);
        }
    }

    /// Settings round-trip through every method, and a changed setting reaches the methods
    /// that read it and no other.
    #[test]
    fn settings_round_trip_and_reach_their_methods() {
        for id in MethodId::ALL {
            let m = id.default_method();
            assert_eq!(id.with_settings(&MethodSettings::of(&m)), m, "{id}");
            assert_eq!(id.with_settings(&MethodSettings::default()), m, "{id}");
        }
        let changed = MethodSettings {
            linear: 7,
            ..MethodSettings::default()
        };
        for id in MethodId::ALL {
            let reads = id.info().params.iter().any(|p| p.field == "linear");
            assert_eq!(
                id.with_settings(&changed) != id.default_method(),
                reads,
                "{id}"
            );
        }
    }

    /// Each ladder sets one of its method's parameters, cheapest first, and its steps reach the
    /// method (a ladder that set another method's field would give the same method every step).
    #[test]
    fn ladders_step_their_own_parameter() {
        for id in MethodId::ALL {
            let info = id.info();
            let Some(ladder) = info.ladder else {
                assert!(
                    info.gpu.stand_in,
                    "{id}: only the ground truth has no ladder"
                );
                continue;
            };
            assert!(info.params.iter().any(|p| p.field == ladder.param), "{id}");
            assert!(ladder.steps.windows(2).all(|w| w[0] < w[1]), "{id}");
            let methods = id.ladder(&MethodSettings::default());
            assert_eq!(methods.len(), ladder.steps.len(), "{id}");
            for w in methods.windows(2) {
                assert_ne!(w[0], w[1], "{id}");
            }
        }
    }

    #[test]
    fn names_are_unique_and_round_trip() {
        let mut names = std::collections::HashSet::new();
        for id in MethodId::ALL {
            assert!(names.insert(id.name()), "{id}");
            assert_eq!(id.to_string().parse::<MethodId>(), Ok(id));
        }
        assert_eq!(
            "Relaxed_Cone".parse::<MethodId>(),
            Ok(MethodId::RelaxedCone)
        );
        let err = "conestep".parse::<MethodId>().unwrap_err();
        assert!(err.to_string().contains("known: relief, pom"), "{err}");
    }
}
