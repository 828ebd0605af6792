//! Projected leading- and trailing-edge pixels of every geometry rung (`heliotwist project`), so the
//! geometry can be checked independently of the renderer and the measurement.

use serde::Serialize;

use crate::camera::{EdgePixels, MountedCamera};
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
    /// Leading- and trailing-edge pixels (u, v) (`leading_edge_px`, `trailing_edge_px`), each
    /// null when it does not project inside the image.
    #[serde(flatten)]
    pub edges: EdgePixels,
}

/// The sensing station's section.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProjectedStation {
    /// Span position (m).
    pub span_m: f64,
    /// True differential twist (deg).
    pub twist_deg: f64,
    /// Leading- and trailing-edge pixels, each null outside the image.
    #[serde(flatten)]
    pub edges: EdgePixels,
}

/// Every rung and the station.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProjectionReport {
    /// The rungs, root first.
    pub rungs: Vec<ProjectedRung>,
    /// The sensing station.
    pub station: ProjectedStation,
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
        .map(|(i, (&r, &t))| ProjectedRung {
            rung: i + 1,
            span_m: r,
            twist_deg: t.to_degrees(),
            edges: camera.edge_pixels(&blade.edges_at(r)),
        })
        .collect();
    ProjectionReport {
        rungs,
        station: ProjectedStation {
            span_m: station_m,
            twist_deg: blade.twist_at(station_m).to_degrees(),
            edges: camera.edge_pixels(&blade.edges_at(station_m)),
        },
    }
}

impl ProjectionReport {
    /// A readable table.
    pub fn to_table(&self) -> String {
        let fmt = |p: &Option<crate::camera::Pixel>| match p {
            Some(q) => format!("({:>9.3}, {:>9.3})", q.x, q.y),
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
                fmt(&r.edges.leading_edge_px),
                fmt(&r.edges.trailing_edge_px)
            ));
        }
        let s = &self.station;
        out.push_str(&format!(
            "  stn | {:>8.3} | {:>11.4} | {} | {}\n",
            s.span_m,
            s.twist_deg,
            fmt(&s.edges.leading_edge_px),
            fmt(&s.edges.trailing_edge_px)
        ));
        out
    }
}
