//! Resolution of the root camera along the span (thesis ch. 4, Figs. 4.8-4.9).
//!
//! The thesis's one-pixel figures: a pixel subtends `atan(pitch / f)` (0.0051 deg); at range `r` it
//! spans `r tan(pixel angle)` (4.6 mm at 52 m); an edge point a half chord from the twist axis that
//! moves by one pixel marks a differential twist of `atan(r tan(pixel angle) / (c / 2))` (0.71 deg).
//! Those are reproduced here (`twist_resolution_deg`), beside the same figure from the actual
//! projection (`twist_resolution_geometric_deg`: one pixel over the leading edge's image-plane speed
//! per radian of twist, by central differences of the full projection), the chord's width in pixels,
//! and the span range in which the whole chord is in view.

use nalgebra::Point2;
use serde::Serialize;

use crate::camera::MountedCamera;
use crate::geometry::{BladeGeometry, Coning, DeformedBlade, TwistProfile};

/// The thesis's stated field of view, Table 4.1 (deg); shown beside the derived one.
pub const THESIS_FOV_DEG: f64 = 9.22;

/// Resolution at one sensing station.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StationResolution {
    /// Span position of the station (m).
    pub station_m: f64,
    /// Distance from the camera to the station's chord centre (m).
    pub range_m: f64,
    /// Angle one pixel subtends (deg).
    pub pixel_angle_deg: f64,
    /// Size of one pixel at the station's range (mm).
    pub displacement_per_pixel_mm: f64,
    /// The thesis's one-pixel differential twist resolution, atan(displacement / (c/2)) (deg).
    pub twist_resolution_deg: f64,
    /// One pixel of leading-edge motion in twist, from the projection's derivative (deg).
    pub twist_resolution_geometric_deg: f64,
    /// Image distance between the leading and trailing edge at the station (px).
    pub chord_width_px: f64,
    /// Leading-edge pixel (u, v) at the station, zero twist.
    pub leading_edge_px: Point2<f64>,
    /// Trailing-edge pixel (u, v) at the station, zero twist.
    pub trailing_edge_px: Point2<f64>,
}

/// The whole `heliotwist resolution` answer.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResolutionReport {
    /// The first (or only) station's figures, also at the top level of the JSON.
    #[serde(flatten)]
    pub primary: StationResolution,
    /// Every station asked for, in order.
    pub stations: Vec<StationResolution>,
    /// Camera name.
    pub camera: String,
    /// Focal length (mm).
    pub focal_length_mm: f64,
    /// Pixel pitch (um).
    pub pixel_pitch_um: f64,
    /// Horizontal field of view, derived from the sensor (deg).
    pub fov_horizontal_deg: f64,
    /// Vertical field of view, derived (deg).
    pub fov_vertical_deg: f64,
    /// Diagonal field of view, derived (deg).
    pub fov_diagonal_deg: f64,
    /// Table 4.1's printed field of view (deg), for comparison.
    pub thesis_fov_deg: f64,
    /// Nearest span position with the whole chord in view, flat untwisted coned blade (m).
    pub visible_from_m: f64,
    /// Farthest span position with the whole chord in view (m).
    pub visible_to_m: f64,
    /// Coning tip deflection used (m).
    pub tip_deflection_m: f64,
    /// Camera height above the blade at the root (m).
    pub camera_offset_m: f64,
    /// Camera tilt toward the blade (deg).
    pub camera_tilt_deg: f64,
}

/// Why a station cannot be analysed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ResolutionError {
    /// The station is not on the blade.
    #[error("station {station_m} m is not on the blade: allowed 0 < station <= {span_m} m")]
    OffBlade {
        /// The station asked for (m).
        station_m: f64,
        /// The span (m).
        span_m: f64,
    },
    /// The station's chord is not fully in the camera's view.
    #[error("station {station_m} m is outside the camera's view: the whole chord is visible from {from_m:.2} m to {to_m:.2} m")]
    OutOfView {
        /// The station asked for (m).
        station_m: f64,
        /// Visible range start (m).
        from_m: f64,
        /// Visible range end (m).
        to_m: f64,
    },
    /// No part of the blade is in view at all.
    #[error(
        "no part of the blade is in the camera's view (check camera.tilt_deg and camera.offset_m)"
    )]
    NothingInView,
}

/// A blade uniformly twisted by `twist_rad` (coned), one element: the reference for the
/// resolution figures.
fn uniform(chord_m: f64, coning: Coning, twist_rad: f64) -> DeformedBlade {
    let geometry = BladeGeometry {
        elements: 1,
        chord_m,
        coning,
    };
    DeformedBlade::from_profile(&geometry, TwistProfile::Uniform, twist_rad)
}

/// A flat, untwisted (but coned) blade.
fn untwisted(chord_m: f64, coning: Coning) -> DeformedBlade {
    uniform(chord_m, coning, 0.0)
}

/// True when both edges of the section at `r_m` project inside the image.
fn chord_in_view(camera: &MountedCamera, blade: &DeformedBlade, r_m: f64) -> bool {
    camera.edge_pixels(&blade.edges_at(r_m)).both().is_some()
}

/// The stretch of span in which the whole chord is in view (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct VisibleSpan {
    /// Nearest span with both edges in the image (m).
    pub from_m: f64,
    /// Farthest (m).
    pub to_m: f64,
}

/// The span range [from, to] with the whole chord in view, to 1 mm.
pub fn visible_span_m(
    camera: &MountedCamera,
    chord_m: f64,
    coning: Coning,
) -> Result<VisibleSpan, ResolutionError> {
    let blade = untwisted(chord_m, coning);
    let span = coning.span_m;
    let steps = 4000;
    let at = |i: usize| span * i as f64 / steps as f64;
    let visible: Vec<usize> = (1..=steps)
        .filter(|&i| chord_in_view(camera, &blade, at(i)))
        .collect();
    let (first, last) = match (visible.first(), visible.last()) {
        (Some(&f), Some(&l)) => (f, l),
        _ => return Err(ResolutionError::NothingInView),
    };
    // Refine each boundary by bisection between the last invisible and first visible sample.
    let refine = |mut lo: f64, mut hi: f64, lo_visible: bool| {
        while hi - lo > 1e-3 {
            let mid = 0.5 * (lo + hi);
            if chord_in_view(camera, &blade, mid) == lo_visible {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    };
    let from = refine(at(first - 1), at(first), false);
    let to = if last == steps {
        span
    } else {
        refine(at(last), at(last + 1), true)
    };
    Ok(VisibleSpan {
        from_m: from,
        to_m: to,
    })
}

/// The resolution figures at one station.
pub fn station_resolution(
    camera: &MountedCamera,
    chord_m: f64,
    coning: Coning,
    station_m: f64,
) -> Result<StationResolution, ResolutionError> {
    let span = coning.span_m;
    if !(station_m.is_finite() && station_m > 0.0 && station_m <= span) {
        return Err(ResolutionError::OffBlade {
            station_m,
            span_m: span,
        });
    }
    let VisibleSpan { from_m, to_m } = visible_span_m(camera, chord_m, coning)?;
    let blade = untwisted(chord_m, coning);
    let out_of_view = || ResolutionError::OutOfView {
        station_m,
        from_m,
        to_m,
    };
    let edges = blade.edges_at(station_m);
    let (le, te) = (edges.leading, edges.trailing);
    let le_px = camera.pixel_from_blade(&le).map_err(|_| out_of_view())?;
    let te_px = camera.pixel_from_blade(&te).map_err(|_| out_of_view())?;
    let centre = nalgebra::center(&le, &te);
    let range_m = (centre - camera.mount.camera_in_blade()).norm();
    let pixel_angle = camera.model.pixel_angle_rad();
    let displacement_m = range_m * pixel_angle.tan();
    // Leading-edge image speed per radian of twist, by central differences on a section twisted
    // uniformly by +/- h (uniform twist = the section's own twist at any station).
    let h = 1e-5;
    let edge_px = |theta: f64| -> Option<Point2<f64>> {
        let b = uniform(chord_m, coning, theta * span / station_m);
        camera
            .pixel_from_blade_unbounded(&b.edges_at(station_m).leading)
            .ok()
    };
    let geometric = match (edge_px(h), edge_px(-h)) {
        (Some(p), Some(m)) => {
            let speed_px_per_rad = (p - m).norm() / (2.0 * h);
            (1.0 / speed_px_per_rad).to_degrees()
        }
        _ => f64::NAN,
    };
    Ok(StationResolution {
        station_m,
        range_m,
        pixel_angle_deg: pixel_angle.to_degrees(),
        displacement_per_pixel_mm: displacement_m * 1e3,
        twist_resolution_deg: (displacement_m / (chord_m / 2.0)).atan().to_degrees(),
        twist_resolution_geometric_deg: geometric,
        chord_width_px: (le_px - te_px).norm(),
        leading_edge_px: le_px,
        trailing_edge_px: te_px,
    })
}

/// The report for one or more stations (the first is the primary).
pub fn resolution_report(
    camera: &MountedCamera,
    chord_m: f64,
    coning: Coning,
    stations_m: &[f64],
) -> Result<ResolutionReport, ResolutionError> {
    assert!(!stations_m.is_empty(), "at least one station");
    let stations = stations_m
        .iter()
        .map(|&s| station_resolution(camera, chord_m, coning, s))
        .collect::<Result<Vec<_>, _>>()?;
    let visible = visible_span_m(camera, chord_m, coning)?;
    let fov = camera.model.field_of_view();
    Ok(ResolutionReport {
        primary: stations[0].clone(),
        stations,
        camera: camera.model.name.clone(),
        focal_length_mm: camera.model.focal_length_mm,
        pixel_pitch_um: camera.model.pixel_pitch_um,
        fov_horizontal_deg: fov.horizontal_deg,
        fov_vertical_deg: fov.vertical_deg,
        fov_diagonal_deg: fov.diagonal_deg,
        thesis_fov_deg: THESIS_FOV_DEG,
        visible_from_m: visible.from_m,
        visible_to_m: visible.to_m,
        tip_deflection_m: coning.tip_deflection_m(),
        camera_offset_m: camera.mount.offset_m,
        camera_tilt_deg: camera.mount.tilt_rad.to_degrees(),
    })
}

impl ResolutionReport {
    /// A readable table.
    pub fn to_table(&self) -> String {
        let mut out = format!(
            "{}: f = {} mm, {} um pixels, FOV {:.2} x {:.2} deg ({:.2} deg diagonal; Table 4.1 prints {} deg)\n",
            self.camera,
            self.focal_length_mm,
            self.pixel_pitch_um,
            self.fov_horizontal_deg,
            self.fov_vertical_deg,
            self.fov_diagonal_deg,
            self.thesis_fov_deg
        );
        out.push_str(&format!(
            "Mount: {:.3} m above the blade, tilted {:+.2} deg toward it; coning tip deflection {:.3} m\n",
            self.camera_offset_m, self.camera_tilt_deg, self.tip_deflection_m
        ));
        out.push_str(&format!(
            "Whole chord in view from {:.2} m to {:.2} m. One pixel subtends {:.6} deg.\n\n",
            self.visible_from_m, self.visible_to_m, self.primary.pixel_angle_deg
        ));
        out.push_str(" station (m) | range (m) | mm/px  | 1-px twist (deg) | geometric (deg) | chord (px) | leading edge (px)  | trailing edge (px)\n");
        out.push_str(&"-".repeat(124));
        out.push('\n');
        for s in &self.stations {
            out.push_str(&format!(
                " {:>11.2} | {:>9.2} | {:>6.3} | {:>16.4} | {:>15.4} | {:>10.1} | ({:>7.1}, {:>7.1}) | ({:>7.1}, {:>7.1})\n",
                s.station_m,
                s.range_m,
                s.displacement_per_pixel_mm,
                s.twist_resolution_deg,
                s.twist_resolution_geometric_deg,
                s.chord_width_px,
                s.leading_edge_px[0],
                s.leading_edge_px[1],
                s.trailing_edge_px[0],
                s.trailing_edge_px[1]
            ));
        }
        out
    }
}
