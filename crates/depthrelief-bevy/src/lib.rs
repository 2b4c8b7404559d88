//! # depthrelief-bevy
//!
//! depthrelief's relief methods as a Bevy material: [`DepthReliefMaterial`], an
//! `ExtendedMaterial` over `StandardMaterial`, so Bevy's PBR lighting, shadows of other
//! objects, fog and tonemapping keep working on the relief. The methods are the crate
//! `depthrelief-bake`'s ([`methods::Method`]): relief mapping, POM, the paper's depth maps (T. Suzuki,
//! "An Accelerated Relief Mapping Using Depth Maps"), maximum mipmaps, cone and relaxed cone
//! stepping and the exact `depthmap-exact`; their WGSL is the same files as
//! `depthrelief-render`'s, imported as the naga_oil module `depthrelief::library`
//! ([`shaders`]).
//!
//! ```no_run
//! use bevy::prelude::*;
//! use depthrelief_bevy::methods::MethodId;
//! use depthrelief_bevy::{relief, DepthReliefMaterial, DepthReliefPlugin};
//!
//! fn setup(
//!     mut commands: Commands,
//!     server: Res<AssetServer>,
//!     mut meshes: ResMut<Assets<Mesh>>,
//!     mut images: ResMut<Assets<Image>>,
//!     mut materials: ResMut<Assets<DepthReliefMaterial>>,
//! ) {
//!     let plane = Plane3d::default().mesh().size(2.0, 2.0).build().with_generated_tangents().unwrap();
//!     commands.spawn((
//!         Mesh3d(meshes.add(plane)),
//!         // Baked on the async pool (cached as rocks.drdm), then drawn with depthmap-exact.
//!         relief(
//!             StandardMaterial::default(),
//!             server.load("rocks.png"),
//!             MethodId::DepthMapExact.default_method(),
//!             0.1,
//!             (&mut materials, &mut images),
//!         ),
//!     ));
//! }
//!
//! App::new()
//!     .add_plugins((DefaultPlugins, DepthReliefPlugin))
//!     .add_systems(Startup, setup)
//!     .run();
//! ```
//!
//! [`relief`] is [`DepthReliefExtension::new`] over placeholder textures and
//! [`BakeRelief::for_method`]; build those yourself for other settings.
//!
//! Conventions are depthrelief's (`docs/method.md`): the height texture stores **depth** in
//! `[0, 1]` (0 on the polygon), `v` grows downward. Meshes need Bevy's tangents
//! (`Mesh::with_generated_tangents`, or glTF's): `T` along `+u` and the sign `w` with
//! `w · N × T` along `-v`, as Bevy's normal mapping reads them; the relief's `+v` is
//! `-w · N × T`. A mesh without tangents is refused with Bevy's missing-attribute error.
#![warn(missing_docs)]

pub mod bake;
pub mod material;
pub mod mesh;
pub mod shaders;
pub mod textures;

use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Arc;

use bevy::app::{App, Plugin, Update};
use bevy::asset::{Assets, Handle};
use bevy::ecs::resource::Resource;
use bevy::ecs::schedule::IntoScheduleConfigs;
use bevy::ecs::system::{Local, Res};
use bevy::image::Image;
use bevy::pbr::{MaterialPlugin, MeshMaterial3d, StandardMaterial};
use bevy::render::render_resource::{CachedPipelineState, PipelineCache, PipelineDescriptor};
use bevy::render::{Render, RenderApp, RenderSystems};
use bevy::shader::Shader;
use thiserror::Error;

pub use bake::{
    BakeCache, BakeRelief, BakedRelief, ReliefAssetRoot, ReliefBakeFailed, ReliefBaked,
};
pub use depthrelief_bake as bake_crate;
pub use depthrelief_bake::methods;
pub use material::{
    method_shader_def, DepthReliefExtension, DepthReliefKey, DepthReliefMaterial,
    DepthReliefUniform, ReliefDisplay,
};
pub use textures::{ReliefData, ReliefLayout, ReliefTextures};

/// A relief material from a `StandardMaterial` and a height image, in one call: the mesh's
/// material (Bevy's PBR of `base` at the relief's hit, drawn with `method` at `depth_scale` uv
/// units deep) and the [`BakeRelief`] that bakes exactly what `method` reads
/// ([`BakeRelief::for_method`]) once `height` has loaded, then fills the material's textures
/// in. Until then the mesh draws flat. Spawn both with the mesh (which needs normals, uvs and
/// tangents):
///
/// ```no_run
/// # use bevy::prelude::*;
/// # use depthrelief_bevy::{relief, DepthReliefMaterial};
/// # use depthrelief_bevy::methods::MethodId;
/// fn setup(
///     mut commands: Commands,
///     server: Res<AssetServer>,
///     mut meshes: ResMut<Assets<Mesh>>,
///     mut materials: ResMut<Assets<DepthReliefMaterial>>,
///     mut images: ResMut<Assets<Image>>,
/// ) {
///     let plane = Plane3d::default().mesh().size(2.0, 2.0).build().with_generated_tangents().unwrap();
///     commands.spawn((
///         Mesh3d(meshes.add(plane)),
///         relief(
///             StandardMaterial::default(),
///             server.load("rocks.png"),
///             MethodId::DepthMapExact.default_method(),
///             0.1,
///             (&mut materials, &mut images),
///         ),
///     ));
/// }
/// ```
#[must_use]
pub fn relief(
    base: StandardMaterial,
    height: Handle<Image>,
    method: methods::Method,
    depth_scale: f32,
    (materials, images): (&mut Assets<DepthReliefMaterial>, &mut Assets<Image>),
) -> (MeshMaterial3d<DepthReliefMaterial>, BakeRelief) {
    let extension =
        DepthReliefExtension::new(method, depth_scale, &ReliefTextures::placeholders(images));
    let bake = BakeRelief::for_method(height, &method, depth_scale);
    (
        MeshMaterial3d(materials.add(DepthReliefMaterial { base, extension })),
        bake,
    )
}

/// [`relief`] with the method chosen for the height map ([`BakeRelief::auto`]: `Method::auto`
/// within `budget`, by charged fetches): the mesh draws flat until the bake is done, then with
/// the choice ([`ReliefBaked::chosen`] says which and why).
#[must_use]
pub fn relief_auto(
    base: StandardMaterial,
    height: Handle<Image>,
    depth_scale: f32,
    budget: methods::auto::AutoMethodBudget,
    (materials, images): (&mut Assets<DepthReliefMaterial>, &mut Assets<Image>),
) -> (MeshMaterial3d<DepthReliefMaterial>, BakeRelief) {
    // Drawn flat until the bake replaces the placeholders and the method.
    let placeholder = methods::MethodId::DepthMapExact.default_method();
    let extension = DepthReliefExtension::new(
        placeholder,
        depth_scale,
        &ReliefTextures::placeholders(images),
    );
    (
        MeshMaterial3d(materials.add(DepthReliefMaterial { base, extension })),
        BakeRelief::auto(height, depth_scale, budget),
    )
}

/// Errors of the plugin's baking and image conversion.
#[derive(Debug, Error)]
pub enum ReliefError {
    /// The image cannot be read as a height map.
    #[error("{name}: {detail}")]
    ImageFormat {
        /// The image (its asset path).
        name: String,
        /// What is wrong.
        detail: String,
    },
    /// The height field refuses the values or size.
    #[error(transparent)]
    Height(#[from] depthrelief_bake::HeightError),
    /// The bake refuses its settings.
    #[error(transparent)]
    Bake(#[from] depthrelief_bake::BakeError),
    /// A cache file could not be written.
    #[error("writing the bake cache: {0}")]
    Cache(String),
    /// `Method::auto` refused its budget or found no method within it.
    #[error("{0}")]
    Auto(String),
}

/// Whether the render pipelines Bevy was asked for are compiled: what a capture, a read-back
/// or a timing waits for before it trusts a frame. Bevy skips a mesh whose pipeline is still
/// compiling (on a software adapter that takes seconds, and its count of frames varies), so a
/// frame drawn too early shows the clear colour where the relief should be.
///
/// [`DepthReliefPlugin`] inserts it into the main world; the render world counts the frames in
/// a row in which no pipeline of its `PipelineCache` was being created, every pipeline that
/// draws [`DepthReliefMaterial`] was compiled (or failed, with Bevy's own error log), at least
/// one such pipeline exists, and none was added. A pipeline is only asked for once its material is prepared and a mesh shows it, so
/// wait for your assets (and [`ReliefBaked`]) first, then for [`PipelineReadiness::ready`].
#[derive(Resource, Clone, Debug, Default)]
pub struct PipelineReadiness(Arc<AtomicU32>);

impl PipelineReadiness {
    /// The settled frames in a row [`PipelineReadiness::ready`] asks for: one to see the cache
    /// settle, and two more in which nothing new was asked for.
    pub const SETTLED_FRAMES: u32 = 3;

    /// Render-world frames in a row in which every pipeline was settled and none was added.
    #[must_use]
    pub fn settled_frames(&self) -> u32 {
        self.0.load(Ordering::Acquire)
    }

    /// Whether the pipelines have been settled for [`PipelineReadiness::SETTLED_FRAMES`]
    /// frames in a row.
    #[must_use]
    pub fn ready(&self) -> bool {
        self.settled_frames() >= Self::SETTLED_FRAMES
    }
}

/// Render world, after the frame's pipelines were processed: counts the settled frames. A
/// frame is settled when no pipeline is still being created, at least one pipeline draws the
/// plugin's material and every such pipeline is compiled (or failed, with Bevy's error log),
/// and the cache holds as many pipelines as the frame before. A pipeline left `Queued` after
/// the cache's processing is one retrying for a shader that is not loaded (Bevy retries those
/// every frame, some forever): it is not waited for, unless it is the material's.
fn track_pipelines(
    cache: Res<PipelineCache>,
    readiness: Res<PipelineReadiness>,
    mut last_count: Local<usize>,
) {
    let (mut count, mut creating, mut relief_ok, mut relief_pending) = (0usize, false, 0u32, false);
    for p in cache.pipelines() {
        count += 1;
        let relief = match &p.descriptor {
            PipelineDescriptor::RenderPipelineDescriptor(d) => d
                .fragment
                .as_ref()
                .is_some_and(|f| f.shader.id() == shaders::MATERIAL_SHADER.id()),
            PipelineDescriptor::ComputePipelineDescriptor(_) => false,
        };
        match &p.state {
            CachedPipelineState::Creating(_) => creating = true,
            CachedPipelineState::Ok(_) if relief => relief_ok += 1,
            CachedPipelineState::Queued if relief => relief_pending = true,
            _ => {}
        }
        if relief && matches!(p.state, CachedPipelineState::Creating(_)) {
            relief_pending = true;
        }
    }
    if !creating && !relief_pending && relief_ok > 0 && count == *last_count {
        readiness.0.fetch_add(1, Ordering::AcqRel);
    } else {
        readiness.0.store(0, Ordering::Release);
    }
    *last_count = count;
}

/// Registers [`DepthReliefMaterial`], the WGSL library module, the baking systems and
/// [`PipelineReadiness`].
#[derive(Clone, Copy, Debug, Default)]
pub struct DepthReliefPlugin;

impl Plugin for DepthReliefPlugin {
    fn build(&self, app: &mut App) {
        {
            let mut shaders = app.world_mut().resource_mut::<Assets<Shader>>();
            // Infallible for a uuid handle.
            let _ = shaders.insert(shaders::LIBRARY_SHADER.id(), shaders::library_shader());
            let _ = shaders.insert(shaders::MATERIAL_SHADER.id(), shaders::material_shader());
        }
        let readiness = PipelineReadiness::default();
        app.add_plugins(MaterialPlugin::<DepthReliefMaterial>::default())
            .insert_resource(readiness.clone())
            .add_systems(Update, (bake::start_bakes, bake::finish_bakes).chain());
        if let Some(render_app) = app.get_sub_app_mut(RenderApp) {
            render_app
                .insert_resource(readiness)
                .add_systems(Render, track_pipelines.in_set(RenderSystems::Cleanup));
        }
    }
}
