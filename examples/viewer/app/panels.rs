//! The viewer's egui panels: the settings on the left, the statistics on the right, the view
//! in the middle, the messages and the file browser.

use super::args::{default_oversample, HeightSource};
use super::camera::{Orbit, SceneChoice};
use super::{
    baked_fetch_label, cone_index, viewer_methods, BakeSettings, CountKind, ErrorOutcome,
    ErrorView, MethodChoice, Settings, SideErrors, ViewMode, Viewer, CONE_KINDS,
    ERROR_SCALE_TEXELS, LEGEND_ERROR,
};
use depthrelief::bake::{
    baked::{ConeGenerator, ConeKind},
    builtin::Builtin,
    heatmap,
    metrics::{self},
    BitDepth,
};
use depthrelief::render::{AoMode, ShadowMode};
use egui::{Color32, RichText};
use std::path::{Path, PathBuf};

impl Viewer {
    /// Draws the whole window.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        self.take_dropped(&ctx);
        self.poll_jobs(&ctx);
        let before = self.settings.clone();
        if !self.messages.is_empty() {
            egui::Panel::top("messages").show(ui, |ui| self.messages_ui(ui));
        }
        egui::Panel::left("settings")
            .resizable(true)
            .default_size(260.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.settings_ui(ui, &ctx));
            });
        egui::Panel::right("stats")
            .resizable(true)
            .default_size(280.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.stats_ui(ui));
            });
        self.apply_changes(&before);
        egui::CentralPanel::default().show(ui, |ui| self.central_ui(ui));
        // The depth-map browser draws no 3D view: nothing to redraw for it.
        let drawing = self.dirty || self.settings.continuous;
        if (drawing && self.settings.view != ViewMode::DepthMaps) || self.busy() {
            ctx.request_repaint();
        }
    }

    fn apply_changes(&mut self, before: &Settings) {
        let now = self.settings.clone();
        if now == *before {
            return;
        }
        self.dirty = true;
        if now.depth_input != before.depth_input {
            if let HeightSource::File(_) = self.height {
                if let Err(e) = self.set_height(self.height.clone(), now.depth_input) {
                    self.settings.depth_input = before.depth_input;
                    self.report(e);
                }
            }
        }
        if now.count != before.count && now.heatmap_auto {
            self.dirty = true;
        }
    }

    fn messages_ui(&mut self, ui: &mut egui::Ui) {
        let mut dismiss = None;
        for (k, m) in self.messages.iter().enumerate() {
            ui.horizontal(|ui| {
                if ui.small_button("dismiss").clicked() {
                    dismiss = Some(k);
                }
                ui.label(
                    RichText::new(format!("error: {m}")).color(Color32::from_rgb(255, 110, 100)),
                );
            });
        }
        if let Some(k) = dismiss {
            self.messages.remove(k);
        }
    }

    fn settings_ui(&mut self, ui: &mut egui::Ui, ctx: &egui::Context) {
        ui.heading("Scene");
        let mut scene = self.scene.clone();
        egui::ComboBox::from_label("scene")
            .selected_text(short_name(&scene.name()))
            .show_ui(ui, |ui| {
                for s in SceneChoice::BUILTIN {
                    let name = s.name();
                    ui.selectable_value(&mut scene, s, name);
                }
                if let SceneChoice::Gltf(_) = &self.scene {
                    let s = self.scene.clone();
                    let name = short_name(&s.name());
                    ui.selectable_value(&mut scene, s, name);
                }
            });
        if scene != self.scene {
            if let Err(e) = self.set_scene(scene) {
                self.report(e);
            }
        }
        ui.horizontal(|ui| {
            if ui.button("Reset camera").clicked() {
                self.orbit = Orbit::new(self.scene.default_view());
                self.dirty = true;
            }
            ui.label(format!(
                "view {:.0},{:.0} x{:.2}",
                self.orbit.azimuth, self.orbit.theta, self.orbit.zoom
            ));
        });

        ui.separator();
        ui.heading("Height map");
        let mut builtin = match &self.height {
            HeightSource::Builtin(b) => Some(*b),
            HeightSource::File(_) => None,
        };
        egui::ComboBox::from_label("height map")
            .selected_text(short_name(&self.height.name()))
            .show_ui(ui, |ui| {
                for b in Builtin::ALL {
                    ui.selectable_value(&mut builtin, Some(b), format!("builtin:{}", b.name()));
                }
            });
        if let Some(b) = builtin {
            if self.height != HeightSource::Builtin(b) {
                if let Err(e) = self.set_height(HeightSource::Builtin(b), self.settings.depth_input)
                {
                    self.report(e);
                }
            }
        }
        ui.checkbox(
            &mut self.settings.depth_input,
            "file is depth (white = deep)",
        );
        let ds = ui.add(
            egui::Slider::new(&mut self.settings.depth_scale, 0.01..=0.5)
                .logarithmic(true)
                .text("depth scale"),
        );
        if (ds.drag_stopped() || (ds.changed() && !ds.dragged()))
            && !self.maps_current()
            && self.bake_job.is_none()
        {
            self.bake_pending = true;
        }
        ui.horizontal(|ui| {
            if ui
                .add_enabled(self.dialog.is_none(), egui::Button::new("Open file..."))
                .clicked()
            {
                self.open_dialog(ctx);
            }
            ui.label("or drop one on the window");
        });
        ui.horizontal(|ui| {
            ui.add(
                egui::TextEdit::singleline(&mut self.path_input)
                    .hint_text("path of a PNG, EXR, glTF or .drdm")
                    .desired_width(170.0),
            );
            if ui.button("Load").clicked() && !self.path_input.trim().is_empty() {
                let path = PathBuf::from(self.path_input.trim());
                self.open(&path);
            }
        });

        ui.separator();
        ui.heading("Method");
        if self.settings.split {
            ui.label("split view: baseline on the left, accelerated on the right");
            method_menu(ui, "baseline", &mut self.settings.baseline);
            method_menu(ui, "accelerated", &mut self.settings.accelerated);
        } else {
            ui.horizontal_wrapped(|ui| {
                for m in viewer_methods() {
                    ui.radio_value(&mut self.settings.method, m, m.name());
                }
            });
            ui.horizontal(|ui| {
                let running = self.auto_job.is_some();
                if ui
                    .add_enabled(!running, egui::Button::new("Choose for this surface"))
                    .on_hover_text(
                        "Method::auto: the cheapest setting of any method that keeps the wrong \
                         surface within 1 % in every sampled view of this height map (the \
                         plane at this view's angle; other meshes at 0° to 80°), by fetches \
                         charged by 8-lane groups",
                    )
                    .clicked()
                {
                    self.start_auto(ui.ctx());
                }
                if let Some(j) = &self.auto_job {
                    ui.label(format!("{} ... {:.0} s", j.what, j.elapsed_s()));
                }
            });
            if let Some(note) = &self.auto_note {
                ui.label(RichText::new(note).weak());
            }
        }
        ui.add(egui::Slider::new(&mut self.settings.linear, 1..=256).text("linear steps"));
        ui.add(egui::Slider::new(&mut self.settings.binary, 0..=16).text("binary steps"));
        ui.label(RichText::new("(relief and depthmap share them; cones: binary)").weak());
        ui.add(egui::Slider::new(&mut self.settings.layers, 1..=256).text("POM layers"));
        ui.add(
            egui::Slider::new(&mut self.settings.max_iterations, 1..=65536)
                .logarithmic(true)
                .text("maxmip, depthmap-exact: max iterations"),
        )
        .on_hover_text(
            "The most fetches (pyramid blocks and leaf cells) per ray; a ray that reaches it \
             stops where it is, in front of the true hit",
        );
        // The cone methods' settings, when a side shows one (the panel stays short otherwise).
        let cone_kinds = self.settings.cone_kinds_shown();
        if !cone_kinds.is_empty() {
            self.cone_settings_ui(ui, &cone_kinds);
        }
        ui.checkbox(
            &mut self.settings.grid_aligned,
            "depthmap: grid-aligned search",
        );
        ui.checkbox(
            &mut self.settings.polar_nearest,
            "depthmap: nearest polar bin",
        );
        ui.checkbox(&mut self.settings.silhouettes, "curved silhouettes")
            .on_hover_text(
                "Every method but the exact reference: the ray bends with the mesh's per-vertex \
             curvature and the pixels whose ray leaves the relief's shell are not drawn, so \
             the outline shows the relief. Shadow and AO rays start at the curved hit and \
             go straight (docs/method.md §10)",
            );
        ui.checkbox(
            &mut self.settings.bracket_start,
            "depthmap: bracket start (4 map fetches)",
        )
        .on_hover_text(
            "The shallowest start over the four directions around the view; with the \
             grid-aligned search, never worse than relief (tests/stability.rs)",
        );

        ui.separator();
        ui.heading("Display");
        for v in [
            ViewMode::Shaded,
            ViewMode::Heatmap,
            ViewMode::Error,
            ViewMode::DepthMaps,
            ViewMode::Level,
        ] {
            ui.radio_value(&mut self.settings.view, v, v.label());
        }
        ui.checkbox(&mut self.settings.lod, "Footprint-aware tracing")
            .on_hover_text(
                "Each pixel traces at the level of detail of its footprint (the searching \
                 methods on the mean mip chain) and fades into what the relief shows along the \
                 view (docs/method.md §11); shadows, AO and curved silhouettes are off while \
                 it is on",
            );
        if self.settings.lod {
            if let Some((_, j)) = &self.lod_job {
                ui.label(format!("{} ... {:.0} s", j.what, j.elapsed_s()));
            }
        }
        ui.checkbox(
            &mut self.settings.split,
            "Split view (baseline | accelerated)",
        );
        if self.settings.view == ViewMode::Heatmap {
            let methods = self.settings.side_methods();
            ui.horizontal_wrapped(|ui| {
                ui.label("count");
                for k in CountKind::ALL {
                    ui.radio_value(&mut self.settings.count, k, k.label(&methods));
                }
            });
            if self.settings.count == CountKind::Shadow && self.settings.shadows == ShadowMode::Off
            {
                ui.label(
                    RichText::new("shadows are off: no shadow ray, 0 fetches (see Light)")
                        .color(Color32::from_rgb(255, 180, 80)),
                );
            }
            ui.checkbox(&mut self.settings.heatmap_auto, "automatic scale");
            ui.add_enabled(
                !self.settings.heatmap_auto,
                egui::Slider::new(&mut self.settings.heatmap_max, 1..=512)
                    .logarithmic(true)
                    .text("scale top"),
            );
        }

        ui.separator();
        ui.heading("Bake");
        self.bake_ui(ui, ctx);

        ui.separator();
        ui.heading("Light");
        ui.add(
            egui::Slider::new(&mut self.settings.light_azimuth, -180.0..=180.0)
                .text("azimuth (deg)"),
        );
        ui.add(
            egui::Slider::new(&mut self.settings.light_elevation, 1.0..=90.0)
                .text("elevation (deg)"),
        );
        egui::ComboBox::from_label("shadows")
            .selected_text(self.settings.shadows.name())
            .show_ui(ui, |ui| {
                for m in ShadowMode::ALL {
                    ui.selectable_value(&mut self.settings.shadows, m, m.name());
                }
            });
        egui::ComboBox::from_label("ambient occlusion")
            .selected_text(self.settings.ao.name())
            .show_ui(ui, |ui| {
                for m in AoMode::ALL {
                    ui.selectable_value(&mut self.settings.ao, m, m.name());
                }
            });
        if self.settings.ao == AoMode::Baked {
            self.baked_ao_ui(ui);
        }
        if self.settings.ao == AoMode::Runtime {
            let ok = self.maps.as_ref().is_some_and(|m| {
                depthrelief::bake::ao::AoParams::default()
                    .validate(m.directions)
                    .is_ok()
            });
            if !ok {
                ui.label(
                    RichText::new(
                        "run-time AO needs depth maps whose azimuth bins its subset divides",
                    )
                    .color(Color32::from_rgb(255, 180, 80)),
                );
            }
        }

        ui.separator();
        ui.heading("Rendering");
        ui.add(egui::Slider::new(&mut self.settings.render_scale, 0.25..=1.0).text("render scale"));
        ui.checkbox(
            &mut self.settings.continuous,
            "draw every frame (keeps measuring GPU ms)",
        );
        let info = self.gpu.adapter_info();
        ui.label(RichText::new(format!("{} ({:?})", info.name, info.backend)).weak());
    }

    /// The settings of the cone methods shown (`kinds`: the kinds of cone map their sides
    /// read): the cone steps, the minimum step, the relaxed generator (with a relaxed side), and
    /// the bars of the cone-map jobs.
    fn cone_settings_ui(&mut self, ui: &mut egui::Ui, kinds: &[ConeKind]) {
        ui.add(
            egui::Slider::new(&mut self.settings.cone_steps, 1..=4096)
                .logarithmic(true)
                .text("cone: steps"),
        )
        .on_hover_text(
            "Both cone methods: the most cone steps (each one fetch of the cone texture, depth \
             and ratio) before the binary search",
        );
        ui.checkbox(
            &mut self.settings.cone_min_step,
            "cone: minimum step (Bán et al.)",
        )
        .on_hover_text(
            "Each cone step goes at least to the ray's next cell border: few steps, but a \
             feature thinner than a cell can be stepped through. Off: Dummer's and Policarpo's \
             stepping (conservative cones then never pass the true hit, and converge slowly)",
        );
        if kinds.contains(&ConeKind::Relaxed) {
            egui::ComboBox::from_label("relaxed-cone generator")
                .selected_text(self.settings.cone_generator.name())
                .show_ui(ui, |ui| {
                    for g in [ConeGenerator::Exact, ConeGenerator::Original] {
                        ui.selectable_value(&mut self.settings.cone_generator, g, g.name());
                    }
                })
                .response
                .on_hover_text(
                    "exact: Bán et al.'s relaxed cones; original: Policarpo & Oliveira's \
                     generator (too wide on gentle back faces). A change builds the relaxed \
                     cone map again",
                );
        }
        for kind in CONE_KINDS {
            if let Some((_, job)) = &self.cones[cone_index(kind)].job {
                ui.add(egui::ProgressBar::new(job.fraction()).text(format!(
                    "{} ... {:.0} %",
                    job.what,
                    100.0 * job.fraction()
                )));
            }
        }
    }

    /// The state of the baked AO under its menu: the job's bar, or what is in use.
    fn baked_ao_ui(&self, ui: &mut egui::Ui) {
        if let Some((_, job)) = &self.ao_job {
            let text = if job.counted() {
                format!("{} ... {:.0} %", job.what, 100.0 * job.fraction())
            } else {
                format!("{} ... {:.1} s", job.what, job.elapsed_s())
            };
            ui.add(
                egui::ProgressBar::new(job.fraction())
                    .animate(!job.counted())
                    .text(text),
            );
            ui.label(RichText::new("drawn without AO until it is done").weak());
        } else if let Some(b) = self.baked_ao.as_ref().filter(|_| self.baked_ao_ready()) {
            ui.label(format!(
                "baked AO: {}x{} texels, computed here in {:.0} ms",
                b.size.0, b.size.1, b.ms
            ));
        } else if self.maps.is_none() || !self.maps_current() {
            ui.label(
                RichText::new("baked AO waits for the depth maps (drawn without AO)")
                    .color(Color32::from_rgb(255, 180, 80)),
            );
        } else {
            ui.label(
                RichText::new("no baked AO for these depth maps (see the error above)")
                    .color(Color32::from_rgb(255, 180, 80)),
            );
        }
    }

    fn bake_ui(&mut self, ui: &mut egui::Ui, ctx: &egui::Context) {
        let b = &mut self.settings.bake;
        ui.add(egui::Slider::new(&mut b.azimuth, 1..=128).text("azimuth bins"));
        ui.add(egui::Slider::new(&mut b.polar, 1..=64).text("polar bins"));
        let before_r = b.resolution;
        egui::ComboBox::from_label("map side R")
            .selected_text(b.resolution.to_string())
            .show_ui(ui, |ui| {
                for r in [8, 16, 32, 64, 128, 256] {
                    ui.selectable_value(&mut b.resolution, r, r.to_string());
                }
            });
        if b.resolution != before_r {
            b.oversample = default_oversample(b.resolution);
        }
        let r = b.resolution;
        egui::ComboBox::from_label("oversample")
            .selected_text(b.oversample.to_string())
            .show_ui(ui, |ui| {
                let mut o = r;
                while o <= 8192 {
                    ui.selectable_value(&mut b.oversample, o, o.to_string());
                    o *= 2;
                }
            });
        ui.horizontal(|ui| {
            ui.label("bits");
            ui.radio_value(&mut b.bits, BitDepth::Eight, "8");
            ui.radio_value(&mut b.bits, BitDepth::Sixteen, "16");
        });
        let baked_with = self.maps.as_ref().map(|m| BakeSettings::of(m));
        let differs = baked_with != Some(self.settings.bake) || !self.maps_current();
        ui.horizontal(|ui| {
            if ui
                .add_enabled(self.bake_job.is_none(), egui::Button::new("Re-bake"))
                .clicked()
            {
                self.start_bake(ctx);
            }
            if differs && self.bake_job.is_none() {
                ui.label(RichText::new("settings differ from the maps in use").weak());
            }
        });
        if let Some(job) = &self.bake_job {
            ui.add(egui::ProgressBar::new(job.fraction()).text(job.what.clone()));
        }
        if let Some(m) = &self.maps {
            ui.label(format!(
                "in use: {}x{} dirs, {}^2 ({}^2 oversampled), {} bits, {}; {}",
                m.directions.azimuth,
                m.directions.polar,
                m.resolution,
                m.oversample,
                m.bits.bits(),
                bytes(m.byte_size()),
                self.maps_from
            ));
            if !self.maps_current() {
                ui.label(
                    RichText::new(
                        "these maps were baked for another height map or depth scale: re-bake",
                    )
                    .color(Color32::from_rgb(255, 180, 80)),
                );
            }
        }
    }

    fn stats_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Statistics");
        let methods = self.settings.side_methods();
        for (k, m) in methods.iter().enumerate() {
            let Some(side) = self.sides.get(k) else {
                continue;
            };
            let Some(st) = self.side_stats.get(k).filter(|_| side.frame.is_some()) else {
                continue;
            };
            ui.label(RichText::new(side_title(&self.settings, k, *m)).strong());
            egui::Grid::new(("stats", k)).num_columns(2).show(ui, |ui| {
                let (w, h) = side.size();
                ui.label("frame");
                ui.label(format!("{w}x{h}, {} relief px", st.relief_pixels));
                ui.end_row();
                ui.label("height fetches");
                ui.label(format!("mean {:.2}, max {}", st.mean_height, st.max_height));
                ui.end_row();
                ui.label(format!("{} fetches", baked_fetch_label(&[*m])));
                ui.label(format!(
                    "mean {:.2}, max {}",
                    st.mean_depthmap, st.max_depthmap
                ));
                ui.end_row();
                if let Some((mean, max)) = st.shadow {
                    ui.label("shadow fetches");
                    ui.label(format!("mean {mean:.2}, max {max}"));
                    ui.end_row();
                }
                if let Some(a) = st.mean_ao {
                    ui.label("mean AO");
                    ui.label(format!("{a:.3} (accessibility)"));
                    ui.end_row();
                }
                ui.label("GPU ms");
                ui.label(side.median_ms().map_or_else(
                    || "-".into(),
                    |ms| format!("{ms:.2} (median of {}, {})", side.times.len(), side.timing),
                ));
                ui.end_row();
                if let Some(e) = self
                    .errors
                    .as_ref()
                    .filter(|e| e.frame_gen == self.frame_gen)
                    .and_then(|e| e.sides.get(k))
                {
                    ui.label("wrong surface");
                    ui.label(format!(
                        "{:.2} % (mean error {:.3} texels)",
                        100.0 * e.stats.wrong_surface_share,
                        e.stats.mean_err_texels
                    ));
                    ui.end_row();
                }
            });
            ui.add_space(6.0);
        }
        ui.label(format!(
            "depth-map memory: {}",
            self.maps
                .as_ref()
                .map_or_else(|| "none yet".into(), |m| bytes(m.byte_size()))
        ));
        ui.label(self.pyramid_line());
        let s = &self.settings;
        if s.side_methods()
            .iter()
            .any(|m| s.method_of(*m).needs_safe_starts())
            || s.shadows == ShadowMode::DepthMapExact
        {
            ui.label(self.starts_line());
        }
        for kind in CONE_KINDS {
            if let Some(line) = self.cone_line(kind) {
                ui.label(line);
            }
        }
        ui.separator();
        let kind = self.settings.count;
        ui.label(format!(
            "{} fetches per pixel (share of relief pixels, %)",
            kind.label(&methods)
        ));
        let n = self.sides.len();
        let colours = [
            Color32::from_rgb(90, 160, 255),
            Color32::from_rgb(255, 150, 60),
        ];
        let charts: Vec<egui_plot::BarChart> = self
            .sides
            .iter()
            .enumerate()
            .filter_map(|(k, s)| {
                let f = s.frame.as_ref()?;
                let hist = super::view::histogram(f, kind);
                let total: u64 = hist.iter().sum::<u64>().max(1);
                let width = 0.8 / n as f64;
                let offset = (k as f64 - (n as f64 - 1.0) / 2.0) * width;
                let bars = hist
                    .iter()
                    .enumerate()
                    .filter(|(_, &c)| c > 0)
                    .map(|(v, &c)| {
                        egui_plot::Bar::new(v as f64 + offset, 100.0 * c as f64 / total as f64)
                            .width(width)
                    })
                    .collect();
                let name = side_title(&self.settings, k, methods.get(k).copied()?);
                Some(egui_plot::BarChart::new(name, bars).color(colours[k % 2]))
            })
            .collect();
        egui_plot::Plot::new("histogram")
            .height(200.0)
            .legend(egui_plot::Legend::default())
            .allow_scroll(false)
            .show(ui, |plot| {
                for c in charts {
                    plot.bar_chart(c);
                }
            });
    }

    fn central_ui(&mut self, ui: &mut egui::Ui) {
        if self.settings.view == ViewMode::DepthMaps {
            self.browser_ui(ui);
            return;
        }
        let methods = self.settings.side_methods();
        let n = methods.len();
        let legend_title = match self.settings.view {
            ViewMode::Heatmap => Some(self.settings.count.legend(&methods)),
            ViewMode::Error => Some(LEGEND_ERROR.to_owned()),
            ViewMode::Level => Some(super::LEGEND_LEVEL.to_owned()),
            _ => None,
        };
        let avail = ui.available_size();
        let gap = 6.0;
        let legend_h = if legend_title.is_some() { 60.0 } else { 0.0 };
        let side_w = ((avail.x - gap * (n as f32 - 1.0)) / n as f32).max(32.0);
        // The views fill the panel, in single and split mode: the cameras frame the scene for
        // the smaller side and keep square pixels at any aspect, so a tall view shows more
        // around the scene, never a stretched one.
        let side_h = (avail.y - legend_h - 32.0).max(32.0);
        let scale = ui.ctx().pixels_per_point() * self.settings.render_scale;
        let px = |v: f32| ((v * scale).round() as u32).clamp(16, 4096);
        if let Err(e) = self.ensure_sides(n, px(side_w), px(side_h)) {
            self.report(e.context("view targets"));
            return;
        }
        let size = egui::vec2(side_w, side_h);
        let maps_current = self.maps_current();
        let mut responses = Vec::new();
        let errors_now = self
            .errors
            .as_ref()
            .filter(|e| e.frame_gen == self.frame_gen && self.settings.view == ViewMode::Error);
        ui.horizontal_top(|ui| {
            ui.spacing_mut().item_spacing.x = gap;
            for (k, &m) in methods.iter().enumerate() {
                ui.vertical(|ui| {
                    ui.set_width(side_w);
                    let mut title = side_title(&self.settings, k, m);
                    if self.settings.method_of(m).needs_depth_maps()
                        && self.maps.is_some()
                        && !maps_current
                    {
                        title.push_str(" (previous depth maps until the bake is done)");
                    }
                    if let Some(kind) = self.settings.method_of(m).cone_kind() {
                        if self.cones[cone_index(kind)].data.is_some() && !self.cone_current(kind) {
                            title.push_str(" (previous cone map until the build is done)");
                        }
                    }
                    if self.settings.ao == AoMode::Baked
                        && self.settings.view == ViewMode::Shaded
                        && !self.baked_ao_ready()
                    {
                        title.push_str(" (no AO until the baked AO is done)");
                    }
                    ui.label(RichText::new(title).strong());
                    if !self.side_ready(m) {
                        let (rect, r) = ui.allocate_exact_size(size, egui::Sense::click_and_drag());
                        ui.painter().rect_filled(rect, 0.0, Color32::from_gray(30));
                        let cone_kind = self.settings.method_of(m).cone_kind();
                        let text = if self.settings.method_of(m).needs_pyramid() {
                            "no min pyramid (see the error above)".to_owned()
                        } else if let Some(kind) = cone_kind {
                            let slot = &self.cones[cone_index(kind)];
                            match (&slot.job, &slot.upload_error) {
                                (Some((_, j)), _) => {
                                    format!("{} ... {:.0} %", j.what, 100.0 * j.fraction())
                                }
                                (None, Some(_)) => {
                                    format!("no {} cone map (see the error above)", kind.name())
                                }
                                (None, None) => format!("no {} cone map yet", kind.name()),
                            }
                        } else {
                            self.bake_job.as_ref().map_or_else(
                                || "no depth maps".to_owned(),
                                |j| format!("{} ... {:.0} %", j.what, 100.0 * j.fraction()),
                            )
                        };
                        ui.painter().text(
                            rect.center(),
                            egui::Align2::CENTER_CENTER,
                            text,
                            egui::FontId::proportional(14.0),
                            Color32::LIGHT_GRAY,
                        );
                        responses.push(r);
                        return;
                    }
                    let id = errors_now
                        .and_then(|e| e.sides.get(k))
                        .map_or(self.sides[k].texture_id, |e| e.texture.id());
                    let r = ui.add(
                        egui::Image::new(egui::load::SizedTexture::new(id, size))
                            .sense(egui::Sense::click_and_drag()),
                    );
                    if self.settings.view == ViewMode::Error && errors_now.is_none() {
                        let frac = self.error_job.as_ref().map_or(0.0, |(_, j)| j.fraction());
                        let bar = egui::Rect::from_center_size(
                            r.rect.center(),
                            egui::vec2(side_w * 0.8, 22.0),
                        );
                        ui.put(
                            bar,
                            egui::ProgressBar::new(frac)
                                .text(format!("error against exact ... {:.0} %", 100.0 * frac)),
                        );
                    }
                    responses.push(r);
                });
            }
        });
        if let Some(title) = legend_title {
            let (top, integer) = if self.settings.view == ViewMode::Error {
                (ERROR_SCALE_TEXELS, false)
            } else if self.settings.view == ViewMode::Level {
                (super::LEVEL_SCALE as f32, true)
            } else {
                (self.settings.heatmap_max as f32, true)
            };
            super::legend::legend(
                ui,
                &title,
                top,
                integer,
                (avail.x * 0.6).clamp(200.0, 600.0),
            );
        }
        let range = self.scene.theta_range();
        for r in &responses {
            if r.dragged() {
                let d = r.drag_delta();
                if d != egui::Vec2::ZERO {
                    self.orbit.drag(d.x, d.y, range);
                    self.dirty = true;
                }
            }
            if r.double_clicked() {
                self.orbit = Orbit::new(self.scene.default_view());
                self.dirty = true;
            }
            if r.hovered() {
                let scroll = ui.input(|i| i.smooth_scroll_delta.y);
                if scroll != 0.0 {
                    self.orbit.wheel(scroll);
                    self.dirty = true;
                }
            }
        }
        // With "draw every frame" the same view is drawn again for its timings: the frame's
        // content (and an error map of it) stays valid.
        if self.dirty || self.settings.continuous {
            let changed = std::mem::take(&mut self.dirty);
            if let Err(e) = self.render(changed) {
                self.report(e.context("drawing the view"));
            }
        }
    }

    fn browser_ui(&mut self, ui: &mut egui::Ui) {
        let Some(set) = self.maps.clone() else {
            ui.label("no depth maps yet (the bake is running)");
            return;
        };
        let d = set.directions;
        self.browser.azimuth_bin = self.browser.azimuth_bin.min(d.azimuth - 1);
        self.browser.polar_bin = self.browser.polar_bin.min(d.polar - 1);
        ui.horizontal(|ui| {
            ui.add(
                egui::Slider::new(&mut self.browser.azimuth_bin, 0..=d.azimuth - 1)
                    .text("azimuth bin"),
            );
            ui.add(
                egui::Slider::new(&mut self.browser.polar_bin, 0..=d.polar - 1).text("polar bin"),
            );
        });
        let layer = d.layer(self.browser.polar_bin, self.browser.azimuth_bin);
        let (polar, azimuth) = d.angles(layer);
        ui.label(format!(
            "layer {layer} of {}: direction polar {:.1} deg, azimuth {:.1} deg ({}^2 texels; white = deep)",
            d.count(),
            polar.to_degrees(),
            azimuth.to_degrees(),
            set.resolution
        ));
        let stale = self
            .browser
            .texture
            .as_ref()
            .is_none_or(|(g, l, _)| *g != self.maps_gen || *l != layer);
        if stale {
            let r = set.resolution;
            let pixels: Vec<Color32> = (0..r * r)
                .map(|i| {
                    let v = set.texel(layer, i % r, i / r);
                    Color32::from_gray((v.clamp(0.0, 1.0) * 255.0).round() as u8)
                })
                .collect();
            let image = egui::ColorImage::new([r as usize, r as usize], pixels);
            let tex = ui
                .ctx()
                .load_texture("depth map", image, egui::TextureOptions::NEAREST);
            self.browser.texture = Some((self.maps_gen, layer, tex));
        }
        if let Some((_, _, tex)) = &self.browser.texture {
            let side = ui.available_size().min_elem().max(64.0);
            ui.image(egui::load::SizedTexture::new(
                tex.id(),
                egui::vec2(side, side),
            ));
        }
    }
}

/// The error maps of an error job's outcome, as textures.
pub(super) fn error_view(ctx: &egui::Context, frame_gen: u64, outcome: ErrorOutcome) -> ErrorView {
    let sides = outcome
        .into_iter()
        .enumerate()
        .map(|(k, (errors, w, h))| {
            let stats = metrics::summarise(&errors);
            let pixels: Vec<Color32> = errors
                .iter()
                .map(|e| {
                    let [r, g, b] = match e {
                        Some(e) => heatmap::heatmap_color(e.texels as f32 / ERROR_SCALE_TEXELS),
                        None => heatmap::NO_RELIEF_SRGB,
                    };
                    Color32::from_rgb(r, g, b)
                })
                .collect();
            let image = egui::ColorImage::new([w as usize, h as usize], pixels);
            let texture = ctx.load_texture(
                format!("error map {k}"),
                image,
                egui::TextureOptions::LINEAR,
            );
            SideErrors { stats, texture }
        })
        .collect();
    ErrorView { frame_gen, sides }
}

/// A menu labelled `label` of every method, choosing `choice`.
fn method_menu(ui: &mut egui::Ui, label: &str, choice: &mut MethodChoice) {
    egui::ComboBox::from_label(label)
        .selected_text(choice.name())
        .show_ui(ui, |ui| {
            for m in viewer_methods() {
                ui.selectable_value(choice, m, m.name());
            }
        });
}

/// The title over side `k` showing method `m`.
fn side_title(settings: &Settings, k: usize, m: MethodChoice) -> String {
    if settings.split {
        if k == 0 {
            format!("baseline: {}", m.name())
        } else {
            format!("accelerated: {}", m.name())
        }
    } else {
        format!("method: {}", m.name())
    }
}

/// The last component of a path (or the whole name when it has none).
fn short_name(name: &str) -> String {
    Path::new(name)
        .file_name()
        .map_or_else(|| name.to_owned(), |f| f.to_string_lossy().into_owned())
}

/// A byte count in KiB or MiB.
pub(super) fn bytes(n: usize) -> String {
    if n >= 1 << 20 {
        format!("{:.2} MiB", n as f64 / f64::from(1 << 20))
    } else {
        format!("{:.1} KiB", n as f64 / 1024.0)
    }
}
