//! A rectangle of pixels: the windows a frame is rendered and read in.

/// A rectangle of pixels: columns `x0 .. x0 + width`, rows `y0 .. y0 + height`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Rect {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
}

impl Rect {
    /// No pixels, at the origin.
    pub const EMPTY: Self = Self {
        x0: 0,
        y0: 0,
        width: 0,
        height: 0,
    };

    /// The part inside a `w` x `h` frame.
    pub fn clipped(&self, w: u32, h: u32) -> Self {
        let x0 = self.x0.min(w);
        let y0 = self.y0.min(h);
        Self {
            x0,
            y0,
            width: self.width.min(w - x0),
            height: self.height.min(h - y0),
        }
    }

    /// Whether the point (u, v) lies inside.
    pub fn contains(&self, u: f64, v: f64) -> bool {
        u >= self.x0 as f64
            && v >= self.y0 as f64
            && u <= (self.x0 + self.width) as f64 - 1.0
            && v <= (self.y0 + self.height) as f64 - 1.0
    }
}
