//! # depthrelief-bevy
//!
//! depthrelief's relief methods as a Bevy material: [`DepthReliefMaterial`], an
//! `ExtendedMaterial` over `StandardMaterial`, so Bevy's PBR lighting, shadows of other
//! objects, fog and tonemapping keep working on the relief. The methods are the crate
//! `depthrelief-bake`'s ([`Method`]): relief mapping, POM, the paper's depth maps (T. Suzuki,
//! "An Accelerated Relief Mapping Using Depth Maps"), maximum mipmaps, cone and relaxed cone
//! stepping and the exact `depthmap-exact`; their WGSL is the same files as
//! `depthrelief-render`'s, imported as the naga_oil module `depthrelief::library`
//! ([`shaders`]).
//!
//! ```no_run
//! use bevy::prelude::*;
//! use depthrelief_bevy::{BakeRelief, DepthReliefExtension, DepthReliefMaterial, DepthReliefPlugin, ReliefTextures};
//! use depthrelief_bevy::methods::{DepthMapParams, Method};
//!
//! fn setup(
//!     mut commands: Commands,
//!     server: Res<AssetServer>,
//!     mut meshes: ResMut<Assets<Mesh>>,
//!     mut images: ResMut<Assets<Image>>,
//!     mut materials: ResMut<Assets<DepthReliefMaterial>>,
//! ) {
//!     let height = server.load("rocks.png");
//!     let material = materials.add(DepthReliefMaterial {
//!         base: StandardMaterial::default(),
//!         extension: DepthReliefExtension::new(
//!             Method::DepthMap(DepthMapParams::default()),
//!             0.1,
//!             &ReliefTextures::placeholders(&mut images),
//!         ),
//!     });
//!     let plane = Plane3d::default().mesh().size(2.0, 2.0).build().with_generated_tangents().unwrap();
//!     commands.spawn((
//!         Mesh3d(meshes.add(plane)),
//!         MeshMaterial3d(material),
//!         BakeRelief::new(height, 0.1), // baked on the async pool, cached as rocks.drdm
//!     ));
//! }
//!
//! App::new()
//!     .add_plugins((DefaultPlugins, DepthReliefPlugin))
//!     .add_systems(Startup, setup)
//!     .run();
//! ```
//!
//! Conventions are depthrelief's (`docs/method.md`): the height texture stores **depth** in
//! `[0, 1]` (0 on the polygon), `v` grows downward, the tangent frame is mikktspace's (`T`
//! along `+u`, `B = sign · N × T` along `+v`), so meshes need tangents
//! (`Mesh::with_generated_tangents`); a mesh without them is refused with Bevy's
//! missing-attribute error.
#![warn(missing_docs)]

pub mod bake;
pub mod material;
pub mod shaders;
pub mod textures;

use bevy::app::{App, Plugin, Update};
use bevy::asset::Assets;
use bevy::ecs::schedule::IntoScheduleConfigs;
use bevy::pbr::MaterialPlugin;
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
}

/// Registers [`DepthReliefMaterial`], the WGSL library module and the baking systems.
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
        app.add_plugins(MaterialPlugin::<DepthReliefMaterial>::default())
            .add_systems(Update, (bake::start_bakes, bake::finish_bakes).chain());
    }
}
