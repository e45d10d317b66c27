//! Force-chain pictures of a frame: disks, contacts coloured and sized by force, the beam.

use super::*;

/// A disk of the granular layer, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disk {
    /// Centre x.
    pub x: f64,
    /// Centre y.
    pub y: f64,
    /// Radius.
    pub radius: f64,
}

/// What a contact touches besides its first disk.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactKind {
    /// Another disk.
    Particle,
    /// A rigid side wall.
    Wall,
    /// The beam surface (the coupled boundary).
    Boundary,
}

/// A contact as a segment: between two disk centres, or from a disk centre to the contact point
/// on a wall or the beam.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// First end, m.
    pub from: (f64, f64),
    /// Second end, m.
    pub to: (f64, f64),
    /// Normal force, N (compressive positive).
    pub normal_force: f64,
    /// What the contact touches.
    pub kind: ContactKind,
}

/// One picture of the force network.
#[derive(Debug, Clone, Default)]
pub struct ForceChains {
    /// Caption (e.g. the time of the frame).
    pub title: String,
    /// The disks, drawn as light outlines.
    pub disks: Vec<Disk>,
    /// The contacts, drawn weakest first so strong chains lie on top.
    pub contacts: Vec<Contact>,
    /// The beam's top surface, drawn as a polyline.
    pub beam: Vec<(f64, f64)>,
    /// The force that gets the full colour and width, N; share it across frames so pictures
    /// compare. Non-positive: the largest force in this frame.
    pub force_scale_n: f64,
    /// Strips the layer is cut into; 0: as many as its aspect needs (pictures set side by side
    /// share one count, so they cut the layer at the same places).
    pub panels: usize,
}

pub(super) const PICTURE_WIDTH: u32 = 1400;
pub(super) const COLOUR_BAR_WIDTH: u32 = 130;
pub(super) const PICTURE_MARGIN: u32 = 12;
pub(super) const PICTURE_X_LABELS: u32 = 44;
pub(super) const PICTURE_Y_LABELS: u32 = 80;
pub(super) const PICTURE_CAPTION: u32 = 36;

impl ForceChains {
    pub(super) fn scale(&self) -> f64 {
        if self.force_scale_n > 0.0 {
            return self.force_scale_n;
        }
        let max = self
            .contacts
            .iter()
            .map(|c| c.normal_force.abs())
            .fold(0.0, f64::max);
        if max > 0.0 { max } else { 1.0 }
    }

    /// The extent of everything drawn, m, with a margin of 4 % of the smaller side (a margin
    /// of the width would waste a strip's worth of a wide layer).
    pub(super) fn bounds(&self) -> ((f64, f64), (f64, f64)) {
        let xs = self
            .disks
            .iter()
            .flat_map(|d| [d.x - d.radius, d.x + d.radius])
            .chain(self.beam.iter().map(|p| p.0))
            .chain(self.contacts.iter().flat_map(|c| [c.from.0, c.to.0]));
        let ys = self
            .disks
            .iter()
            .flat_map(|d| [d.y - d.radius, d.y + d.radius])
            .chain(self.beam.iter().map(|p| p.1))
            .chain(self.contacts.iter().flat_map(|c| [c.from.1, c.to.1]));
        let ((x0, x1), (y0, y1)) = (extent(xs), extent(ys));
        let span = (x1 - x0).min(y1 - y0);
        let pad = if span > 0.0 {
            0.04 * span
        } else {
            0.04 * (x1 - x0).max(y1 - y0).max(1e-9)
        };
        ((x0 - pad, x1 + pad), (y0 - pad, y1 + pad))
    }

    /// Width of the plotting region in pixels (the picture width less the colour bar, margins
    /// and tick labels).
    pub(super) fn plot_width() -> f64 {
        f64::from(PICTURE_WIDTH - COLOUR_BAR_WIDTH - 2 * PICTURE_MARGIN - PICTURE_Y_LABELS)
    }

    pub(super) fn chart_on<'a, DB: DrawingBackend>(
        area: &'a DrawingArea<DB, Shift>,
        ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64)),
    ) -> Result<ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>, String> {
        ChartBuilder::on(area)
            .margin(PICTURE_MARGIN)
            .x_label_area_size(PICTURE_X_LABELS)
            .y_label_area_size(PICTURE_Y_LABELS)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)
    }
}

/// The colour of a contact carrying `fraction` of the scale force: light grey for weak contacts
/// (the background network), through orange and red to near black for the strongest chains.
pub fn force_colour(fraction: f64) -> RGBColor {
    const STOPS: [(f64, (f64, f64, f64)); 4] = [
        (0.0, (205.0, 205.0, 205.0)),
        (0.35, (253.0, 174.0, 97.0)),
        (0.7, (215.0, 48.0, 39.0)),
        (1.0, (64.0, 0.0, 13.0)),
    ];
    let f = fraction.clamp(0.0, 1.0);
    let i = STOPS.iter().rposition(|s| s.0 <= f).unwrap_or(0).min(2);
    let ((f0, c0), (f1, c1)) = (STOPS[i], STOPS[i + 1]);
    let s = (f - f0) / (f1 - f0);
    let mix = |a: f64, b: f64| (a + s * (b - a)).round() as u8;
    RGBColor(mix(c0.0, c1.0), mix(c0.1, c1.1), mix(c0.2, c1.2))
}

/// Stroke width in pixels for a contact carrying `fraction` of the scale force.
pub(super) fn force_width(fraction: f64) -> u32 {
    1 + (6.0 * fraction.clamp(0.0, 1.0)).round() as u32
}

pub(super) fn disk_outline(d: &Disk) -> Vec<(f64, f64)> {
    const SIDES: usize = 24;
    (0..=SIDES)
        .map(|k| {
            let a = 2.0 * std::f64::consts::PI * k as f64 / SIDES as f64;
            (d.x + d.radius * a.cos(), d.y + d.radius * a.sin())
        })
        .collect()
}

/// A layer much wider than tall is cut into side-by-side strips stacked top to bottom, each at
/// most this many times wider than tall, so disks stay large enough to see.
pub(super) const PANEL_ASPECT: f64 = 5.0;
pub(super) const MAX_PANELS: usize = 4;

impl ForceChains {
    pub(super) fn panels(&self) -> usize {
        if self.panels > 0 {
            return self.panels.min(MAX_PANELS);
        }
        let ((x0, x1), (y0, y1)) = self.bounds();
        let aspect = (x1 - x0) / (y1 - y0);
        ((aspect / PANEL_ASPECT).ceil() as usize).clamp(1, MAX_PANELS)
    }

    /// How far drawn items reach beyond their centres: a contact is at most a diameter long.
    pub(super) fn reach(&self) -> f64 {
        2.5 * self.disks.iter().map(|d| d.radius).fold(0.0, f64::max)
    }

    /// The strips' data ranges for a plotting region of `pixels`: strip `k` of `n` shows the
    /// core `[x0 + k s, x0 + (k + 1) s]` (`s` the step) with `reach` on either side, so items
    /// drawn from a core never leave their strip; heights are widened for an equal scale.
    pub(super) fn strip(&self, k: usize, n: usize, (pw, ph): (f64, f64)) -> Strip {
        let ((x0, x1), (y0, y1)) = self.bounds();
        let reach = if n > 1 { self.reach() } else { 0.0 };
        let width = ((y1 - y0) * pw / ph).max(ForceChains::strip_width(x1 - x0, n, reach));
        let height = width * ph / pw;
        let step = width - 2.0 * reach;
        let start = if n == 1 {
            0.5 * (x0 + x1 - width)
        } else {
            x0 + k as f64 * step
        };
        // Core edges from one formula, so neighbouring cores meet exactly.
        let edge = |j: usize| x0 + j as f64 * step + reach;
        let core = (
            if k == 0 { f64::NEG_INFINITY } else { edge(k) },
            if k + 1 == n {
                f64::INFINITY
            } else {
                edge(k + 1)
            },
        );
        let mid_y = 0.5 * (y0 + y1);
        Strip {
            x: (start, start + width),
            y: (mid_y - 0.5 * height, mid_y + 0.5 * height),
            core,
        }
    }

    /// The narrowest strip width with which `n` strips overlapping by `2 reach` span `dx`.
    pub(super) fn strip_width(dx: f64, n: usize, reach: f64) -> f64 {
        (dx + 2.0 * (n as f64 - 1.0) * reach) / n as f64
    }

    pub(super) fn draw_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        (k, n): (usize, usize),
        scale: f64,
    ) -> Result<(Range<i32>, Range<i32>), String> {
        // Building a chart draws nothing: the first one only measures the plotting region.
        let (px, py) = ForceChains::chart_on(area, self.bounds())?
            .plotting_area()
            .get_pixel_range();
        let pixels = (f64::from(px.end - px.start), f64::from(py.end - py.start));
        let strip = self.strip(k, n, pixels);
        let mut chart = ForceChains::chart_on(area, (strip.x, strip.y))?;
        let mut mesh = chart.configure_mesh();
        mesh.disable_mesh()
            .y_desc("y (m)")
            .x_label_formatter(&|v| tick_label(*v))
            .y_label_formatter(&|v| tick_label(*v))
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16));
        if k + 1 == n {
            mesh.x_desc("x (m)");
        }
        mesh.draw().map_err(err)?;
        let mine = |x: f64| x >= strip.core.0 && x < strip.core.1;
        let outline = RGBColor(170, 185, 205).stroke_width(1);
        chart
            .draw_series(
                self.disks
                    .iter()
                    .filter(|d| mine(d.x))
                    .map(|d| PathElement::new(disk_outline(d), outline)),
            )
            .map_err(err)?;
        let mut order: Vec<&Contact> = self
            .contacts
            .iter()
            .filter(|c| mine(0.5 * (c.from.0 + c.to.0)))
            .collect();
        order.sort_by(|a, b| a.normal_force.abs().total_cmp(&b.normal_force.abs()));
        chart
            .draw_series(order.into_iter().map(|c| {
                let f = c.normal_force.abs() / scale;
                PathElement::new(
                    vec![c.from, c.to],
                    force_colour(f).stroke_width(force_width(f)),
                )
            }))
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new(
                clip_polyline(&self.beam, strip.x.0, strip.x.1),
                RGBColor(31, 80, 160).stroke_width(3),
            ))
            .map_err(err)?;
        Ok(chart.plotting_area().get_pixel_range())
    }
}

/// One strip of a force-chain picture.
pub(super) struct Strip {
    /// Data range across, m.
    pub(super) x: (f64, f64),
    /// Data range up, m.
    pub(super) y: (f64, f64),
    /// The x range whose disks and contacts (by midpoint) this strip draws.
    pub(super) core: (f64, f64),
}

/// The part of a polyline (sorted by x) between `xa` and `xb`, cut exactly at both.
pub(super) fn clip_polyline(points: &[(f64, f64)], xa: f64, xb: f64) -> Vec<(f64, f64)> {
    let cut = |p: (f64, f64), q: (f64, f64), x: f64| {
        let s = (x - p.0) / (q.0 - p.0);
        (x, p.1 + s * (q.1 - p.1))
    };
    let mut out = Vec::new();
    for (i, &p) in points.iter().enumerate() {
        if p.0 >= xa && p.0 <= xb {
            if let Some(&prev) = i.checked_sub(1).and_then(|j| points.get(j))
                && prev.0 < xa
            {
                out.push(cut(prev, p, xa));
            }
            out.push(p);
            if let Some(&next) = points.get(i + 1)
                && next.0 > xb
            {
                out.push(cut(p, next, xb));
            }
        }
    }
    out
}

impl Figure for ForceChains {
    fn size(&self) -> (u32, u32) {
        let n = self.panels();
        let ((x0, x1), (y0, y1)) = self.bounds();
        let reach = if n > 1 { self.reach() } else { 0.0 };
        let width = ForceChains::strip_width(x1 - x0, n, reach);
        let ph = (ForceChains::plot_width() * (y1 - y0) / width).clamp(120.0, 1000.0);
        let panel = ph.round() as u32 + 2 * PICTURE_MARGIN + PICTURE_X_LABELS;
        (PICTURE_WIDTH, PICTURE_CAPTION + n as u32 * panel)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn {
        let (main, bar) = root.split_horizontally(PICTURE_WIDTH - COLOUR_BAR_WIDTH);
        let main = main.titled(&self.title, ("sans-serif", 22)).map_err(err)?;
        let n = self.panels();
        let scale = self.scale();
        let mut rows = (i32::MAX, i32::MIN);
        for (k, area) in main.split_evenly((n, 1)).iter().enumerate() {
            let (_, py) = self.draw_panel(area, (k, n), scale)?;
            rows = (rows.0.min(py.start), rows.1.max(py.end));
        }
        // The plotting rows are the backend's pixels; the bar's margins are within this area,
        // which need not start at the top (a picture below another in a stack).
        let (_, top) = root.get_base_pixel();
        let (_, root_height) = root.dim_in_pixel();
        let rows = (
            (rows.0 - top).max(0) as u32,
            root_height.saturating_sub((rows.1 - top).max(0) as u32),
        );
        draw_colour_bar(&bar, scale, rows)
    }
}

/// The force scale: the colour ramp against normal force in N, with bars as wide as the lines.
/// `(top, bottom)` are the pixel rows above and below the picture's plotting region, so the bar
/// spans the same height.
pub(super) fn draw_colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    scale: f64,
    (top, bottom): (u32, u32),
) -> Drawn {
    let mut chart = ChartBuilder::on(area)
        .margin_top(top)
        .margin_bottom(bottom)
        .margin_right(8)
        .y_label_area_size(64)
        .build_cartesian_2d(0.0..1.0, 0.0..scale)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc("normal force (N)")
        .y_label_formatter(&|v| tick_label(*v))
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .draw()
        .map_err(err)?;
    const LEVELS: usize = 64;
    chart
        .draw_series((0..LEVELS).map(|i| {
            let (a, b) = (i as f64 / LEVELS as f64, (i + 1) as f64 / LEVELS as f64);
            let mid = 0.5 * (a + b);
            let width = f64::from(force_width(mid)) / 7.0;
            Rectangle::new(
                [(0.0, a * scale), (width.max(0.15), b * scale)],
                force_colour(mid).filled(),
            )
        }))
        .map_err(err)?;
    Ok(())
}

/// Draw a force-chain picture to `stem.svg` and `stem.png`.
pub fn force_chains(picture: &ForceChains, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    render(picture, stem)
}

/// Force-chain pictures one above the other on one force scale, so a pair (settled and pushed
/// up, rolling resistance off and on) can be read side by side: each keeps its own title and
/// colour bar; the scale is the largest force over all of them unless one is given.
#[derive(Debug, Clone, Default)]
pub struct ChainsStack {
    /// The pictures, top to bottom.
    pub pictures: Vec<ForceChains>,
}

impl ChainsStack {
    /// The pictures with their force scale set to the largest force of any of them (where one
    /// sets none of its own) and all cut into as many strips as the one that needs most.
    pub fn on_one_scale(mut pictures: Vec<ForceChains>) -> ChainsStack {
        let scale = pictures
            .iter()
            .flat_map(|p| p.contacts.iter().map(|c| c.normal_force.abs()))
            .fold(0.0, f64::max);
        let panels = pictures.iter().map(ForceChains::panels).max().unwrap_or(1);
        for p in &mut pictures {
            if p.force_scale_n <= 0.0 && scale > 0.0 {
                p.force_scale_n = scale;
            }
            p.panels = panels;
        }
        ChainsStack { pictures }
    }
}

impl Figure for ChainsStack {
    fn size(&self) -> (u32, u32) {
        let height = self.pictures.iter().map(|p| p.size().1).sum::<u32>();
        (PICTURE_WIDTH, height.max(1))
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn {
        let mut rest = root.clone();
        for (k, p) in self.pictures.iter().enumerate() {
            if k + 1 == self.pictures.len() {
                p.draw(&rest)?;
            } else {
                let (top, bottom) = rest.split_vertically(p.size().1);
                p.draw(&top)?;
                rest = bottom;
            }
        }
        Ok(())
    }
}

/// Draw force-chain pictures stacked on one scale to `stem.svg` and `stem.png`.
pub fn force_chains_stack(stack: &ChainsStack, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    render(stack, stem)
}
