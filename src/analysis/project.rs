//! Projected leading- and trailing-edge pixels of every geometry rung (`heliotwist project`), so the
//! geometry can be checked independently of the renderer and the measurement.

use nalgebra::Point2;
use serde::Serialize;

use crate::camera::MountedCamera;
use crate::geometry::DeformedBlade;

/// One rung as the camera sees it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProjectedRung {
    /// Geometry rung index, 1 = root.
    pub rung: usize,
    /// Span position (m).
    pub span_m: f64,
    /// True differential twist theta_i - theta_1 (deg).
    pub twist_deg: f64,
    /// Leading-edge pixel (u, v), or null when it does not project inside the image.
    pub leading_edge_px: Option<[f64; 2]>,
    /// Trailing-edge pixel (u, v), or null.
    pub trailing_edge_px: Option<[f64; 2]>,
}

/// The sensing station's section.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProjectedStation {
    /// Span position (m).
    pub span_m: f64,
    /// True differential twist (deg).
    pub twist_deg: f64,
    /// Leading-edge pixel, or null.
    pub leading_edge_px: Option<[f64; 2]>,
    /// Trailing-edge pixel, or null.
    pub trailing_edge_px: Option<[f64; 2]>,
}

/// Every rung and the station.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProjectionReport {
    /// The rungs, root first.
    pub rungs: Vec<ProjectedRung>,
    /// The sensing station.
    pub station: ProjectedStation,
}

fn px(camera: &MountedCamera, p: &nalgebra::Point3<f64>) -> Option<[f64; 2]> {
    camera
        .pixel_from_blade(p)
        .ok()
        .map(|q: Point2<f64>| [q.x, q.y])
}

/// Project every rung of `blade` and the section at `station_m`.
pub fn project_blade(
    camera: &MountedCamera,
    blade: &DeformedBlade,
    station_m: f64,
) -> ProjectionReport {
    let rungs = blade
        .rung_span_m
        .iter()
        .zip(&blade.twist_rad)
        .enumerate()
        .map(|(i, (&r, &t))| {
            let (le, te) = blade.edges_at(r);
            ProjectedRung {
                rung: i + 1,
                span_m: r,
                twist_deg: t.to_degrees(),
                leading_edge_px: px(camera, &le),
                trailing_edge_px: px(camera, &te),
            }
        })
        .collect();
    let (le, te) = blade.edges_at(station_m);
    ProjectionReport {
        rungs,
        station: ProjectedStation {
            span_m: station_m,
            twist_deg: blade.twist_at(station_m).to_degrees(),
            leading_edge_px: px(camera, &le),
            trailing_edge_px: px(camera, &te),
        },
    }
}

impl ProjectionReport {
    /// A readable table.
    pub fn to_table(&self) -> String {
        let fmt = |p: &Option<[f64; 2]>| match p {
            Some([u, v]) => format!("({u:>9.3}, {v:>9.3})"),
            None => format!("{:^22}", "out of view"),
        };
        let mut out = String::from(
            " rung | span (m) | twist (deg) | leading edge (px)      | trailing edge (px)\n",
        );
        out.push_str(&"-".repeat(82));
        out.push('\n');
        for r in &self.rungs {
            out.push_str(&format!(
                " {:>4} | {:>8.3} | {:>11.4} | {} | {}\n",
                r.rung,
                r.span_m,
                r.twist_deg,
                fmt(&r.leading_edge_px),
                fmt(&r.trailing_edge_px)
            ));
        }
        let s = &self.station;
        out.push_str(&format!(
            "  stn | {:>8.3} | {:>11.4} | {} | {}\n",
            s.span_m,
            s.twist_deg,
            fmt(&s.leading_edge_px),
            fmt(&s.trailing_edge_px)
        ));
        out
    }
}
