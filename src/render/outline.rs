//! The renderer's blade outline: the polygons of one frame in pixels and their exact-coverage,
//! PSF-blurred signal within a clip, into the renderer's scratch buffers ([`BladeBuffers`]).

use super::defocus::Defocus;
use super::polygons::{grow_bounds, near_span_m, polygons, EMPTY_BOUNDS};

use super::psf::{blur_sparse, psf_radius, Sparse};
use super::raster::Coverage;
use super::rect::Rect;
use super::scene::Scene;
use crate::camera::MountedCamera;
use crate::geometry::DeformedBlade;

/// Where the last window is, for the renderer's internal use.
#[derive(Debug, Clone, Copy)]
pub(super) struct Window {
    pub(super) x0: i64,
    pub(super) y0: i64,
    pub(super) width: usize,
    pub(super) height: usize,
}

/// The optics of one frame: the Gaussian part of the PSF and, with an aperture, the defocus of
/// every pixel of the blade.
pub(super) struct Optics {
    /// The Gaussian's sigma (px).
    pub(super) sigma: f64,
    /// The Gaussian's truncation radius (px).
    pub(super) radius: usize,
    /// The defocus discs, with an aperture.
    pub(super) defocus: Option<Defocus>,
}

impl Optics {
    /// The optics of `blade` seen by `camera` in `scene`.
    pub(super) fn new(camera: &MountedCamera, blade: &DeformedBlade, scene: &Scene) -> Self {
        let sigma = scene.gaussian_sigma_px(&camera.model);
        let defocus = scene.aperture.as_ref().and_then(|a| {
            Defocus::new(
                camera,
                blade,
                a,
                sigma,
                near_span_m(camera, blade),
                blade.coning.span_m,
            )
        });
        // With a defocus the Gaussian is inside each source's kernel.
        let radius = if defocus.is_some() {
            0
        } else {
            psf_radius(sigma)
        };
        Self {
            sigma,
            radius,
            defocus,
        }
    }

    /// How far (px) a source pixel's light reaches: the disc's half-size and the Gaussian's.
    pub(super) fn reach(&self) -> usize {
        self.radius + self.defocus.as_ref().map_or(0, |d| d.reach)
    }

    /// The margin (px) a window needs around the pixels it renders.
    pub(super) fn margin(&self) -> i64 {
        self.reach() as i64 + 1
    }
}

/// The blade's outline for one frame: its polygons, the pixel box they cover (with the optics'
/// margin) and the optics.
pub(super) struct Outline {
    pub(super) polys: super::polygons::Polygons,
    /// Columns x0..x1, rows y0..y1 (clamped to the frame).
    pub(super) x0: i64,
    pub(super) y0: i64,
    pub(super) x1: i64,
    pub(super) y1: i64,
    pub(super) optics: Optics,
}

impl Outline {
    pub(super) fn margin(&self) -> i64 {
        self.optics.margin()
    }
}

/// Which buffer holds a window's final signal.
#[derive(Debug, Clone, Copy, Default)]
enum Stage {
    /// The coverage signal (no PSF).
    #[default]
    Sharp,
    /// After the defocus discs (the Gaussian inside them).
    Defocused,
    /// After the Gaussian.
    Blurred,
}

/// The renderer's buffers for the blade: the coverage accumulator, the signal before and after
/// the defocus and the Gaussian, each row's covered columns, the last clip's window and the
/// blade's whole window.
#[derive(Debug)]
pub(super) struct BladeBuffers {
    pub(super) coverage: Coverage,
    pub(super) signal: Sparse,
    defocused: Sparse,
    /// The defocus scatter's accumulator.
    accumulator: Vec<f64>,
    stage: Stage,
    pub(super) tmp: Sparse,
    pub(super) out: Sparse,
    pub(super) spans: Vec<(usize, usize)>,
    pub(super) window: Option<Window>,
    /// The blade's whole window (before any clipping), for the stars.
    pub(super) blade_box: Option<Window>,
}

impl Default for BladeBuffers {
    fn default() -> Self {
        Self {
            coverage: Coverage::new(0, 0, 0, 0),
            signal: Sparse::default(),
            defocused: Sparse::default(),
            accumulator: Vec::new(),
            stage: Stage::Sharp,
            tmp: Sparse::default(),
            out: Sparse::default(),
            spans: Vec::new(),
            window: None,
            blade_box: None,
        }
    }
}

impl BladeBuffers {
    /// The last window's final signal (after whatever optics the scene has).
    pub(super) fn result(&self) -> &Sparse {
        match self.stage {
            Stage::Sharp => &self.signal,
            Stage::Defocused => &self.defocused,
            Stage::Blurred => &self.out,
        }
    }

    /// The blade's outline, sampled finely where it may cross `rows` (all of it without), and
    /// the stars' exclusion box into `blade_box`. None when nothing of the blade is in the frame.
    pub(super) fn outline(
        &mut self,
        camera: &MountedCamera,
        blade: &DeformedBlade,
        scene: &Scene,
        station_m: f64,
        rows: Option<(f64, f64)>,
        optics: Optics,
    ) -> Option<Outline> {
        self.blade_box = None;
        let margin = optics.margin();
        let polys = polygons(camera, blade, scene, station_m, rows)?;
        let (w, h) = (camera.model.width_px as i64, camera.model.height_px as i64);
        // The pixels within the PSF's reach of a box (xmin, ymin, xmax, ymax), clamped to the
        // frame: columns x0..x1, rows y0..y1; None when empty.
        let pixels = |[xmin, ymin, xmax, ymax]: [f64; 4]| {
            let (x0, x1) = (
                ((xmin.floor() as i64) - margin).clamp(0, w),
                ((xmax.ceil() as i64) + margin + 1).clamp(0, w),
            );
            let (y0, y1) = (
                ((ymin.floor() as i64) - margin).clamp(0, h),
                ((ymax.ceil() as i64) + margin + 1).clamp(0, h),
            );
            (x1 > x0 && y1 > y0).then_some((x0, y0, x1, y1))
        };
        let bounds = polys
            .body
            .iter()
            .chain(polys.tapes.iter().flatten())
            .fold(EMPTY_BOUNDS, grow_bounds);
        let (x0, y0, x1, y1) = pixels(bounds)?;
        // The stars' exclusion box, from the coarse samples (the same for a window and the whole
        // frame, so a window's stars are the whole frame's).
        self.blade_box = pixels(polys.coarse_bounds).map(|(bx0, by0, bx1, by1)| Window {
            x0: bx0,
            y0: by0,
            width: (bx1 - bx0) as usize,
            height: (by1 - by0) as usize,
        });
        Some(Outline {
            polys,
            x0,
            y0,
            x1,
            y1,
            optics,
        })
    }

    /// Compute the signal of the outline's pixels inside `clip` (and the PSF's reach around it;
    /// all of them without) into the scratch buffers (`signal`, blurred into `out`) and `window`.
    /// None when the clip holds none of the blade's pixels.
    pub(super) fn signal_in(
        &mut self,
        scene: &Scene,
        outline: &Outline,
        clip: Option<Rect>,
    ) -> Option<()> {
        self.window = None;
        let (mut x0, mut y0, mut x1, mut y1) = (outline.x0, outline.y0, outline.x1, outline.y1);
        let radius = outline.optics.radius;
        // With a defocus, the reach of the discs near the clip's rows (not the blade's widest).
        let margin = match (&outline.optics.defocus, clip) {
            (Some(d), Some(r)) => {
                d.reach_over_rows(r.y0 as i64, (r.y0 + r.height) as i64) as i64 + 1
            }
            _ => outline.margin(),
        };
        if let Some(r) = clip {
            // Only what the rectangle's pixels need: the rectangle and the PSF's reach around it
            // (the coverage is exact in any window, so those pixels come out the same).
            x0 = x0.max(r.x0 as i64 - margin);
            y0 = y0.max(r.y0 as i64 - margin);
            x1 = x1.min((r.x0 + r.width) as i64 + margin);
            y1 = y1.min((r.y0 + r.height) as i64 + margin);
            if x1 <= x0 || y1 <= y0 {
                return None;
            }
        }
        let polys = &outline.polys;
        let (ww, wh) = ((x1 - x0) as usize, (y1 - y0) as usize);
        let (mem, tape_dn) = (scene.membrane_dn(), scene.tape_dn());
        // All polygons in one accumulation, weighted by their signal: body and tapes are disjoint,
        // the batten lies on the body and adds the tape-minus-membrane difference.
        self.coverage.reset(x0, y0, ww, wh);
        self.coverage.add_polygon_weighted(&polys.body, mem);
        for t in &polys.tapes {
            self.coverage.add_polygon_weighted(t, tape_dn);
        }
        if let Some(b) = &polys.batten {
            self.coverage.add_polygon_weighted(b, tape_dn - mem);
        }
        self.signal.prepare(ww, wh);
        self.spans.clear();
        self.spans.resize(wh, (0, 0));
        for r in 0..wh {
            if let Some((c0, deposits)) = self.coverage.row_deposits(r) {
                let dst = self.signal.row(r, c0, c0 + deposits.len());
                let mut acc = 0.0;
                for (d, a) in dst.iter_mut().zip(deposits) {
                    acc += a;
                    *d = acc;
                }
                self.spans[r] = (c0, c0 + deposits.len());
            }
        }
        self.stage = Stage::Sharp;
        if let Some(defocus) = &outline.optics.defocus {
            // Only the clip's pixels are read: spread onto them alone.
            let dest = match clip {
                Some(r) => {
                    let c0 = (r.x0 as i64 - x0).clamp(0, ww as i64) as usize;
                    let c1 = ((r.x0 + r.width) as i64 - x0).clamp(0, ww as i64) as usize;
                    let r0 = (r.y0 as i64 - y0).clamp(0, wh as i64) as usize;
                    let r1 = ((r.y0 + r.height) as i64 - y0).clamp(0, wh as i64) as usize;
                    ((c0, c1), (r0, r1))
                }
                None => ((0, ww), (0, wh)),
            };
            defocus.spread(
                &self.signal,
                &mut self.defocused,
                &mut self.accumulator,
                (x0, y0),
                (ww, wh),
                dest,
                &mut self.spans,
            );
            self.stage = Stage::Defocused;
        }
        // With a defocus the Gaussian is in its kernels (radius 0): one stage or the other.
        if radius > 0 {
            blur_sparse(
                &self.signal,
                &mut self.tmp,
                &mut self.out,
                ww,
                wh,
                outline.optics.sigma,
                radius,
                &mut self.spans,
            );
            self.stage = Stage::Blurred;
        }
        self.window = Some(Window {
            x0,
            y0,
            width: ww,
            height: wh,
        });
        Some(())
    }
}
