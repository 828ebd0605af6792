//! The measurement's last stages on real frames: the default scenario's frame of a 10 deg
//! collective twist, with pixels inside the regions the measurement reads overwritten from the
//! input and the prior moved by it (up to 1 deg), measured from that prior - so the fits converge
//! and the sigma's propagation (`measure::sigma`) and the locking correction (`measure::locking`)
//! run on what the input makes of the edges. `measure_roi`'s frames are too small to fit. It must
//! never panic. Run:
//! `RUSTC_BOOTSTRAP=1 cargo fuzz run measure_perturbed -s none --release -- -max_total_time=600`
#![no_main]

use std::cell::RefCell;
use std::sync::OnceLock;

use heliotwist::geometry::{DeformedBlade, TwistProfile};
use heliotwist::measure::{Measurer, Prior};
use heliotwist::render::{render_frame, Frame};
use heliotwist::scenario::Scenario;
use libfuzzer_sys::fuzz_target;

struct Setup {
    measurer: Measurer,
    prior: Prior,
    /// The pixels (index into the frame) the measurement reads from that prior.
    readable: Vec<usize>,
}

fn setup() -> &'static Setup {
    static S: OnceLock<Setup> = OnceLock::new();
    S.get_or_init(|| {
        let s = Scenario::default();
        let mut measurer = s.measurer().expect("default scenario");
        let prior = FRAME.with(|f| {
            measurer
                .measure(&f.borrow(), None)
                .expect("the default frame measures")
                .as_prior()
        });
        // Then the prior's path only (the whole-region search is `measure_frame`'s).
        measurer.config.search_on_failure = false;
        let width = measurer.camera.model.width_px as usize;
        let readable = measurer
            .read_rects(prior)
            .expect("the prior's regions")
            .iter()
            .flat_map(|r| {
                (r.y0..r.y0 + r.height).flat_map(move |y| {
                    (r.x0..r.x0 + r.width).map(move |x| y as usize * width + x as usize)
                })
            })
            .collect();
        Setup {
            measurer,
            prior,
            readable,
        }
    })
}

thread_local! {
    static FRAME: RefCell<Frame> = RefCell::new({
        let s = Scenario::default();
        let camera = s.mounted_camera().expect("camera");
        let blade = DeformedBlade::from_profile(
            &s.blade_geometry(),
            TwistProfile::Collective,
            10f64.to_radians(),
        );
        render_frame(&camera, &blade, &s.scene(1023, true), s.station_m(), 1)
    });
}

fuzz_target!(|data: &[u8]| {
    if data.len() < 4 {
        return;
    }
    let setup = setup();
    let (head, edits) = data.split_at(4);
    let mut prior = setup.prior;
    prior.differential_twist_rad += (head[0] as f64 - 128.0) / 128.0 * 1f64.to_radians();
    prior.solar_pressure_pa *= 0.5 + head[1] as f64 / 255.0;
    prior.twist_gradient_rad_per_m += (head[2] as f64 - 128.0) * 1e-5;
    FRAME.with(|f| {
        let mut frame = f.borrow_mut();
        let mut undo = Vec::new();
        {
            let raw: &mut [u16] = &mut frame;
            for e in edits.chunks_exact(4) {
                let k = u16::from_le_bytes([e[0], e[1]]) as usize;
                let Some(&i) = setup.readable.get(k % setup.readable.len().max(1)) else {
                    continue;
                };
                undo.push((i, raw[i]));
                raw[i] = u16::from_le_bytes([e[2], e[3]]) % (1024 + (head[3] as u16 & 1) * 64);
            }
        }
        let _ = setup.measurer.measure(&frame, Some(prior));
        let raw: &mut [u16] = &mut frame;
        for (i, v) in undo.into_iter().rev() {
            raw[i] = v;
        }
    });
});
