//! The field from above as an RGB image: what `render_mode="rgb_array"` returns. The true
//! positions of the frame vision was made from, drawn plainly: field, lines, goals, both teams'
//! robots (a square with a dot at its front) and the ball.

use coach_core::field::{
    BALL_RADIUS, CENTER_RADIUS, FIELD_WIDTH, GOAL_AREA_DEPTH, GOAL_AREA_WIDTH, GOAL_DEPTH, GOAL_WIDTH, HALF_LENGTH,
    HALF_WIDTH, ROBOT_SIZE,
};
use coach_core::world::RawFrame;
use numpy::{PyArray1, PyArray3, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

const MARGIN: f32 = GOAL_DEPTH + 0.03;
const GRASS: [u8; 3] = [28, 110, 52];
const OUTSIDE: [u8; 3] = [20, 20, 20];
const LINE: [u8; 3] = [235, 235, 235];
const GOAL: [u8; 3] = [120, 120, 120];
const YELLOW: [u8; 3] = [240, 210, 40];
const BLUE: [u8; 3] = [40, 90, 230];
const BALL: [u8; 3] = [255, 130, 20];
const FRONT: [u8; 3] = [20, 20, 20];

struct Canvas {
    width: usize,
    height: usize,
    scale: f32,
    pixels: Vec<u8>,
}

impl Canvas {
    fn new(width: u32) -> Canvas {
        let width = width as usize;
        let scale = width as f32 / (2.0 * (HALF_LENGTH + MARGIN));
        let height = ((FIELD_WIDTH + 2.0 * 0.03) * scale).round().max(1.0) as usize;
        Canvas { width, height, scale, pixels: OUTSIDE.repeat(width * height) }
    }

    /// The field point at the centre of pixel (column, row).
    fn point(&self, col: usize, row: usize) -> (f32, f32) {
        let x = (col as f32 + 0.5) / self.scale - (HALF_LENGTH + MARGIN);
        let y = (self.height as f32 / 2.0 - (row as f32 + 0.5)) / self.scale;
        (x, y)
    }

    /// Paints every pixel whose centre is inside `shape`, within the box `(x0, y0)–(x1, y1)`.
    fn fill(&mut self, (x0, y0, x1, y1): (f32, f32, f32, f32), colour: [u8; 3], shape: impl Fn(f32, f32) -> bool) {
        let col = |x: f32| ((x + HALF_LENGTH + MARGIN) * self.scale).floor().clamp(0.0, self.width as f32) as usize;
        let row =
            |y: f32| ((self.height as f32 / 2.0 - y * self.scale).floor()).clamp(0.0, self.height as f32) as usize;
        for r in row(y1)..(row(y0) + 1).min(self.height) {
            for c in col(x0)..(col(x1) + 1).min(self.width) {
                let (x, y) = self.point(c, r);
                if shape(x, y) {
                    let at = (r * self.width + c) * 3;
                    if let Some(px) = self.pixels.get_mut(at..at + 3) {
                        px.copy_from_slice(&colour);
                    }
                }
            }
        }
    }

    fn rect(&mut self, (x0, y0, x1, y1): (f32, f32, f32, f32), colour: [u8; 3]) {
        self.fill((x0, y0, x1, y1), colour, |x, y| x >= x0 && x <= x1 && y >= y0 && y <= y1);
    }

    fn disc(&mut self, (cx, cy): (f32, f32), radius: f32, colour: [u8; 3]) {
        let b = (cx - radius, cy - radius, cx + radius, cy + radius);
        self.fill(b, colour, |x, y| (x - cx).powi(2) + (y - cy).powi(2) <= radius * radius);
    }

    fn outline(&mut self, (x0, y0, x1, y1): (f32, f32, f32, f32)) {
        let w = 1.5 / self.scale;
        self.rect((x0, y0, x1, y0 + w), LINE);
        self.rect((x0, y1 - w, x1, y1), LINE);
        self.rect((x0, y0, x0 + w, y1), LINE);
        self.rect((x1 - w, y0, x1, y1), LINE);
    }

    fn robot(&mut self, (cx, cy, heading): (f32, f32, f32), colour: [u8; 3]) {
        let (s, c) = heading.sin_cos();
        let half = ROBOT_SIZE / 2.0;
        let reach = half * std::f32::consts::SQRT_2;
        self.fill((cx - reach, cy - reach, cx + reach, cy + reach), colour, |x, y| {
            let (dx, dy) = (x - cx, y - cy);
            (dx * c + dy * s).abs() <= half && (-dx * s + dy * c).abs() <= half
        });
        self.disc((cx + 0.6 * half * c, cy + 0.6 * half * s), half * 0.3, FRONT);
    }
}

/// `frame` drawn `width` pixels wide.
pub fn field_image<'py>(py: Python<'py>, frame: &RawFrame, width: u32) -> PyResult<Bound<'py, PyArray3<u8>>> {
    if !(64..=4096).contains(&width) {
        return Err(PyValueError::new_err(format!("width must be 64..=4096 pixels, not {width}")));
    }
    let mut canvas = Canvas::new(width);
    canvas.rect((-HALF_LENGTH, -HALF_WIDTH, HALF_LENGTH, HALF_WIDTH), GRASS);
    for sign in [-1.0f32, 1.0] {
        let back = sign * (HALF_LENGTH + GOAL_DEPTH);
        let (gx0, gx1) = if sign < 0.0 { (back, -HALF_LENGTH) } else { (HALF_LENGTH, back) };
        canvas.rect((gx0, -GOAL_WIDTH / 2.0, gx1, GOAL_WIDTH / 2.0), GOAL);
        let line = sign * (HALF_LENGTH - GOAL_AREA_DEPTH);
        let (ax0, ax1) = if sign < 0.0 { (-HALF_LENGTH, line) } else { (line, HALF_LENGTH) };
        canvas.outline((ax0, -GOAL_AREA_WIDTH / 2.0, ax1, GOAL_AREA_WIDTH / 2.0));
    }
    canvas.outline((-HALF_LENGTH, -HALF_WIDTH, HALF_LENGTH, HALF_WIDTH));
    let w = 1.5 / canvas.scale;
    canvas.rect((-w / 2.0, -HALF_WIDTH, w / 2.0, HALF_WIDTH), LINE);
    let ring = |x: f32, y: f32| {
        let r = (x * x + y * y).sqrt();
        (CENTER_RADIUS - w..=CENTER_RADIUS).contains(&r)
    };
    canvas.fill((-CENTER_RADIUS, -CENTER_RADIUS, CENTER_RADIUS, CENTER_RADIUS), LINE, ring);
    for (robots, colour) in [(&frame.yellow, YELLOW), (&frame.blue, BLUE)] {
        for r in robots.iter().filter(|r| r.x.is_finite() && r.y.is_finite() && r.orientation.is_finite()) {
            canvas.robot((r.x, r.y, r.orientation), colour);
        }
    }
    if let Some(ball) = frame.ball.filter(|b| b.x.is_finite() && b.y.is_finite()) {
        canvas.disc((ball.x, ball.y), BALL_RADIUS, BALL);
    }
    let (height, width) = (canvas.height, canvas.width);
    PyArray1::from_vec(py, canvas.pixels).reshape([height, width, 3])
}
