//! The camera's view of the blade edges and rungs (thesis Fig. 4.10), drawn with `imageproc`.

use image::{Rgb, RgbImage};
use imageproc::drawing::{draw_hollow_rect_mut, draw_line_segment_mut};
use imageproc::rect::Rect;

use crate::camera::MountedCamera;
use crate::geometry::DeformedBlade;

const LEADING: Rgb<u8> = Rgb([80, 200, 255]);
const TRAILING: Rgb<u8> = Rgb([255, 190, 60]);
const RUNG: Rgb<u8> = Rgb([150, 150, 150]);
const STATION: Rgb<u8> = Rgb([255, 40, 40]);
const FRAME: Rgb<u8> = Rgb([70, 70, 70]);

/// The camera's view of the blade edges and rungs, with the station marked (thesis Fig. 4.10): a
/// full-resolution image in pixel coordinates. Leading edge blue, trailing edge orange, rungs grey,
/// the station's edge points as red crosses.
pub fn camera_view(camera: &MountedCamera, blade: &DeformedBlade, station_m: f64) -> RgbImage {
    let (w, h) = (camera.model.width_px, camera.model.height_px);
    let mut img = RgbImage::new(w, h);
    draw_hollow_rect_mut(&mut img, Rect::at(0, 0).of_size(w, h), FRAME);
    let span = blade.coning.span_m;
    let samples = 4000;
    let mut prev: [Option<(f32, f32)>; 2] = [None, None];
    for i in 0..=samples {
        let r = span * i as f64 / samples as f64;
        let e = blade.edges_at(r);
        for (k, (p, colour)) in [(e.leading, LEADING), (e.trailing, TRAILING)]
            .into_iter()
            .enumerate()
        {
            let q = camera
                .pixel_from_blade(&p)
                .ok()
                .map(|q| (q.x as f32, q.y as f32));
            if let (Some(a), Some(b)) = (prev[k], q) {
                draw_line_segment_mut(&mut img, a, b, colour);
            }
            prev[k] = q;
        }
    }
    for &r in &blade.rung_span_m {
        if let Some([a, b]) = camera.edge_pixels(&blade.edges_at(r)).both() {
            draw_line_segment_mut(
                &mut img,
                (a.x as f32, a.y as f32),
                (b.x as f32, b.y as f32),
                RUNG,
            );
        }
    }
    // The station's edge points as thick red X markers, as in Fig. 4.10.
    let station = camera.edge_pixels(&blade.edges_at(station_m));
    for q in [station.leading_edge_px, station.trailing_edge_px]
        .into_iter()
        .flatten()
    {
        {
            let (x, y) = (q.x as f32, q.y as f32);
            for d in [-1.0_f32, 0.0, 1.0] {
                draw_line_segment_mut(
                    &mut img,
                    (x - 10.0 + d, y - 10.0),
                    (x + 10.0 + d, y + 10.0),
                    STATION,
                );
                draw_line_segment_mut(
                    &mut img,
                    (x - 10.0 + d, y + 10.0),
                    (x + 10.0 + d, y - 10.0),
                    STATION,
                );
            }
        }
    }
    img
}
