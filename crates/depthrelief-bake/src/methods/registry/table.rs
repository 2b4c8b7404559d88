//! The rows of the registry: one [`MethodInfo`] per method, in the order of [`MethodId::ALL`].

use super::{BakedData, Counters, GpuEntry, Ladder, MethodId, MethodInfo, Param};
use crate::baked::ConeKind;

const LINEAR: Param = Param {
    field: "linear",
    flag: "--linear",
    doc: "linear search steps over the full depth",
};
const BINARY: Param = Param {
    field: "binary",
    flag: "--binary",
    doc: "binary search halvings",
};
const MAX_ITERATIONS: Param = Param {
    field: "max_iterations",
    flag: "--max-iterations",
    doc: "the most walk iterations per ray",
};
const CONE_PARAMS: [Param; 3] = [
    Param {
        field: "max_steps",
        flag: "--cone-steps",
        doc: "the most cone steps",
    },
    BINARY,
    Param {
        field: "min_step",
        flag: "--no-min-step",
        doc: "Bán et al.'s minimum step to the next cell border (on by default)",
    },
];
const HEIGHT_FETCHES: &str = "height";
/// Linear steps or layers of the marching methods.
const MARCH_LADDER: [u32; 6] = [8, 16, 32, 64, 128, 256];
/// Iteration caps of the pyramid walks.
const WALK_LADDER: [u32; 6] = [16, 32, 64, 128, 256, 4096];
/// Cone steps of both cone kinds.
const CONE_LADDER: [u32; 7] = [8, 15, 32, 64, 128, 256, 512];

/// Every method, in the order of [`MethodId::ALL`] (a test checks the two agree).
pub static REGISTRY: [MethodInfo; 8] = [
    MethodInfo {
        id: MethodId::Relief,
        name: "relief",
        label: "relief",
        summary: "relief mapping: linear then binary search (Policarpo et al. 2005)",
        exact: false,
        ours: false,
        reads: BakedData::NONE,
        params: &[LINEAR, BINARY],
        counters: Counters {
            height: HEIGHT_FETCHES,
            baked: None,
        },
        gpu: GpuEntry {
            entry: "method_relief",
            function: "trace_relief",
            file: "relief.wgsl",
            stand_in: false,
        },
        ladder: Some(Ladder {
            param: "linear",
            steps: &MARCH_LADDER,
        }),
        cpu_module: "relief",
    },
    MethodInfo {
        id: MethodId::Pom,
        name: "pom",
        label: "POM",
        summary: "parallax occlusion mapping as Bevy ships it (layers by view angle)",
        exact: false,
        ours: false,
        reads: BakedData::NONE,
        params: &[Param {
            field: "max_layers",
            flag: "--layers",
            doc: "layers at grazing incidence",
        }],
        counters: Counters {
            height: HEIGHT_FETCHES,
            baked: None,
        },
        gpu: GpuEntry {
            entry: "method_pom",
            function: "trace_pom",
            file: "pom.wgsl",
            stand_in: false,
        },
        ladder: Some(Ladder {
            param: "max_layers",
            steps: &MARCH_LADDER,
        }),
        cpu_module: "pom",
    },
    MethodInfo {
        id: MethodId::DepthMap,
        name: "depthmap",
        label: "depth maps (the paper)",
        summary: "the paper's method: depth-map start, then linear and binary search",
        exact: false,
        ours: true,
        reads: BakedData {
            depth_maps: true,
            ..BakedData::NONE
        },
        params: &[
            LINEAR,
            BINARY,
            Param {
                field: "grid_aligned",
                flag: "--grid-aligned",
                doc: "march on relief's own sample grid from the start",
            },
            Param {
                field: "start_filter",
                flag: "--start",
                doc: "the start from one direction bin (the paper) or the bracketing four",
            },
        ],
        counters: Counters {
            height: HEIGHT_FETCHES,
            baked: Some("depth-map"),
        },
        gpu: GpuEntry {
            entry: "method_depthmap",
            function: "trace_depthmap",
            file: "depthmap.wgsl",
            stand_in: false,
        },
        ladder: Some(Ladder {
            param: "linear",
            steps: &MARCH_LADDER,
        }),
        cpu_module: "depthmap",
    },
    MethodInfo {
        id: MethodId::DepthMapExact,
        name: "depthmap-exact",
        label: "depthmap-exact (ours)",
        summary: "ours: a safe start per direction cell, then the min-pyramid walk with the exact \
                  leaf solve: exact at every view",
        exact: true,
        ours: true,
        reads: BakedData {
            depth_maps: false,
            pyramid: true,
            safe_starts: true,
            cones: None,
        },
        params: &[MAX_ITERATIONS],
        counters: Counters {
            height: HEIGHT_FETCHES,
            baked: Some("safe-start + pyramid-block"),
        },
        gpu: GpuEntry {
            entry: "method_depthmap_exact",
            function: "trace_depthmap_exact",
            file: "depthmap_exact.wgsl",
            stand_in: false,
        },
        ladder: Some(Ladder {
            param: "max_iterations",
            steps: &WALK_LADDER,
        }),
        cpu_module: "depthmap_exact",
    },
    MethodInfo {
        id: MethodId::MaxMip,
        name: "maxmip",
        label: "maxmip",
        summary: "maximum-mipmap tracing through the min pyramid with the exact leaf solve \
                  (Tevs et al. 2008): exact",
        exact: true,
        ours: false,
        reads: BakedData {
            pyramid: true,
            ..BakedData::NONE
        },
        params: &[MAX_ITERATIONS],
        counters: Counters {
            height: HEIGHT_FETCHES,
            baked: Some("pyramid-block"),
        },
        gpu: GpuEntry {
            entry: "method_maxmip",
            function: "trace_maxmip",
            file: "maxmip.wgsl",
            stand_in: false,
        },
        ladder: Some(Ladder {
            param: "max_iterations",
            steps: &WALK_LADDER,
        }),
        cpu_module: "maxmip",
    },
    MethodInfo {
        id: MethodId::Cone,
        name: "cone",
        label: "cone",
        summary: "cone step mapping over conservative cones (Dummer 2006) with the robust \
                  minimum step (Bán et al. 2024), then binary search",
        exact: false,
        ours: false,
        reads: BakedData {
            cones: Some(ConeKind::Conservative),
            ..BakedData::NONE
        },
        params: &CONE_PARAMS,
        counters: Counters {
            height: HEIGHT_FETCHES,
            baked: None,
        },
        gpu: GpuEntry {
            entry: "method_cone",
            function: "trace_cone",
            file: "cone.wgsl",
            stand_in: false,
        },
        ladder: Some(Ladder {
            param: "max_steps",
            steps: &CONE_LADDER,
        }),
        cpu_module: "cone",
    },
    MethodInfo {
        id: MethodId::RelaxedCone,
        name: "relaxed-cone",
        label: "relaxed cone",
        summary: "relaxed cone stepping (Policarpo & Oliveira 2007), then binary search",
        exact: false,
        ours: false,
        reads: BakedData {
            cones: Some(ConeKind::Relaxed),
            ..BakedData::NONE
        },
        params: &CONE_PARAMS,
        counters: Counters {
            height: HEIGHT_FETCHES,
            baked: None,
        },
        gpu: GpuEntry {
            entry: "method_relaxed_cone",
            function: "trace_relaxed_cone",
            file: "cone.wgsl",
            stand_in: false,
        },
        ladder: Some(Ladder {
            param: "max_steps",
            steps: &CONE_LADDER,
        }),
        cpu_module: "cone",
    },
    MethodInfo {
        id: MethodId::Exact,
        name: "exact",
        label: "exact",
        summary: "the exact ground-truth intersector (CPU; the GPU draws a dense relief march)",
        exact: true,
        ours: true,
        reads: BakedData::NONE,
        params: &[],
        counters: Counters {
            height: "cell",
            baked: None,
        },
        gpu: GpuEntry {
            entry: "method_exact",
            function: "trace_relief",
            file: "relief.wgsl",
            stand_in: true,
        },
        ladder: None,
        cpu_module: "exact",
    },
];
