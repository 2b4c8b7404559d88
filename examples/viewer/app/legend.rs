//! The colour legend under a heatmap, drawn with egui: the ramp of
//! `depthrelief::bake::heatmap` (the one the shader uses), ticks from `heatmap::ticks` with
//! their values, and the title as a label (so tests can find it).

use depthrelief::bake::heatmap;
use egui::{Color32, Pos2, Rect, Sense, Stroke, Vec2};

/// Height of the colour bar, points.
const BAR_HEIGHT: f32 = 14.0;

/// The legend: `title`, then a bar from 0 to `scale_max` with ticks (labels `unit`-suffixed
/// at the top end), `width` points wide.
pub fn legend(ui: &mut egui::Ui, title: &str, scale_max: f32, integer: bool, width: f32) {
    ui.vertical(|ui| {
        ui.set_width(width);
        ui.label(egui::RichText::new(title).strong());
        let (rect, _) = ui.allocate_exact_size(Vec2::new(width, BAR_HEIGHT + 16.0), Sense::hover());
        let painter = ui.painter_at(rect);
        let margin = 12.0;
        let bar = Rect::from_min_max(
            Pos2::new(rect.left() + margin, rect.top()),
            Pos2::new(rect.right() - margin, rect.top() + BAR_HEIGHT),
        );
        let steps = 96;
        let w = bar.width() / steps as f32;
        for k in 0..steps {
            let t = (k as f32 + 0.5) / steps as f32;
            let [r, g, b] = heatmap::heatmap_color(t);
            let x = bar.left() + k as f32 * w;
            painter.rect_filled(
                Rect::from_min_max(
                    Pos2::new(x, bar.top()),
                    Pos2::new(x + w + 0.5, bar.bottom()),
                ),
                0.0,
                Color32::from_rgb(r, g, b),
            );
        }
        let ink = ui.visuals().text_color();
        let ticks: Vec<f32> = if integer {
            heatmap::ticks(scale_max.round().max(1.0) as u32)
                .into_iter()
                .map(|t| t as f32)
                .collect()
        } else {
            (0..=4).map(|k| scale_max * k as f32 / 4.0).collect()
        };
        for t in ticks {
            let x = bar.left() + t / scale_max.max(1e-6) * bar.width();
            painter.line_segment(
                [Pos2::new(x, bar.bottom()), Pos2::new(x, bar.bottom() + 3.0)],
                Stroke::new(1.0, ink),
            );
            let text = if integer {
                format!("{t:.0}")
            } else {
                format!("{t:.1}")
            };
            painter.text(
                Pos2::new(x, bar.bottom() + 3.0),
                egui::Align2::CENTER_TOP,
                text,
                egui::FontId::proportional(11.0),
                ink,
            );
        }
    });
}
