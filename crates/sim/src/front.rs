//! The Pareto fronts of a sweep, kept as the rows stream past, in memory that does not grow
//! with the number of points.
//!
//! A point of a completed shift is on a front when no other such point is at least as good in
//! both objectives and better in one (smaller is better in both). [`Fronts::add`] keeps only
//! the points that are undominated so far: a new point beaten by a kept one is dropped, and a
//! new point drops the kept ones it beats. Dominance is transitive, so a point beaten by a
//! point dropped earlier is also beaten by whatever dropped that one, and the kept set is at
//! every moment exactly the front of the points seen so far. It holds the front, not the grid.
//!
//! The grey cloud of every completed point in the figure is not kept point by point either:
//! [`Cloud`] marks the cells of a fixed raster over the objectives' ranges (tracked by
//! [`Fronts`]), one dot a cell, so the figure's size is bounded whatever the number of points.

use crate::recorder::fmt_f64;

/// What the Pareto fronts need of one point; NaN where its shift did not complete.
#[derive(Debug, Clone, PartialEq)]
pub struct Objectives {
    /// Its settings.
    pub settings: Vec<(String, f64)>,
    /// Shift duration, s.
    pub duration_s: f64,
    /// |lock-up torque step|, N·m.
    pub step_abs_nm: f64,
    /// Relative RMS tracking error, -.
    pub rms_rel: f64,
}

/// A point of a front: its index in the whole grid, its settings and its two objectives.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontPoint {
    /// Index of the point in the whole grid (the `point` column of `sweep.csv`).
    pub index: usize,
    /// Its settings.
    pub settings: Vec<(String, f64)>,
    /// Shift duration, s.
    pub x: f64,
    /// The other objective (|lock-up step| in N·m, or relative tracking RMS).
    pub y: f64,
}

/// One of the two fronts, with its axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Front {
    /// `step` or `rms`, the `front` column of `pareto.csv`.
    pub name: &'static str,
    /// Label of the x axis, with unit.
    pub x_label: &'static str,
    /// Label of the y axis, with unit.
    pub y_label: &'static str,
    /// The points undominated so far, in grid order once [`Fronts::fronts`] returns them.
    pub points: Vec<FrontPoint>,
    /// (x min, x max, y min, y max) over every completed point seen, or infinities if none.
    pub bounds: (f64, f64, f64, f64),
}

impl Front {
    fn new(name: &'static str, y_label: &'static str) -> Front {
        Front {
            name,
            x_label: "shift duration [s]",
            y_label,
            points: Vec::new(),
            bounds: (
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
            ),
        }
    }

    fn add(&mut self, index: usize, settings: &[(String, f64)], x: f64, y: f64) {
        if !(x.is_finite() && y.is_finite()) {
            return;
        }
        let b = &mut self.bounds;
        *b = (b.0.min(x), b.1.max(x), b.2.min(y), b.3.max(y));
        let beats =
            |ax: f64, ay: f64, bx: f64, by: f64| ax <= bx && ay <= by && (ax < bx || ay < by);
        if self.points.iter().any(|p| beats(p.x, p.y, x, y)) {
            return;
        }
        self.points.retain(|p| !beats(x, y, p.x, p.y));
        self.points.push(FrontPoint {
            index,
            settings: settings.to_vec(),
            x,
            y,
        });
    }

    /// The y objective of a point for this front.
    pub fn y_of(&self, o: &Objectives) -> f64 {
        if self.name == "step" {
            o.step_abs_nm
        } else {
            o.rms_rel
        }
    }
}

/// Both fronts of a sweep: shift duration against |lock-up step| and against tracking RMS.
#[derive(Debug, Clone, PartialEq)]
pub struct Fronts {
    fronts: [Front; 2],
}

impl Default for Fronts {
    fn default() -> Self {
        Fronts {
            fronts: [
                Front::new("step", "|lock-up step| [N m]"),
                Front::new("rms", "tracking RMS [-]"),
            ],
        }
    }
}

impl Fronts {
    /// Takes in point `index` of the grid; points that did not complete a shift are left out.
    pub fn add(&mut self, index: usize, o: &Objectives) {
        for f in &mut self.fronts {
            let y = f.y_of(o);
            f.add(index, &o.settings, o.duration_s, y);
        }
    }

    /// The two fronts, each in grid order.
    pub fn fronts(&self) -> Vec<Front> {
        let mut out = self.fronts.to_vec();
        for f in &mut out {
            f.points.sort_by_key(|p| p.index);
        }
        out
    }

    /// `pareto.csv`: `front, point`, the settings (`keys`), `shift_duration_s, y`.
    pub fn csv(&self, keys: &[String]) -> String {
        let mut out = String::from("front,point");
        for k in keys {
            out.push(',');
            out.push_str(k);
        }
        out.push_str(",shift_duration_s,y\n");
        for f in self.fronts() {
            for p in &f.points {
                let mut row = vec![f.name.to_string(), p.index.to_string()];
                row.extend(p.settings.iter().map(|(_, v)| fmt_f64(*v)));
                row.push(fmt_f64(p.x));
                row.push(fmt_f64(p.y));
                out.push_str(&row.join(","));
                out.push('\n');
            }
        }
        out
    }
}

/// Cells of the cloud raster across x and y: finer than the figure's 3 px dots, so that one
/// dot a cell looks like one dot a point.
pub const CLOUD_CELLS: (usize, usize) = (240, 200);

/// The completed points of one front's panel, as occupied cells of a
/// [`CLOUD_CELLS`] raster over `bounds`.
#[derive(Debug, Clone, PartialEq)]
pub struct Cloud {
    bounds: (f64, f64, f64, f64),
    bits: Vec<u64>,
}

impl Cloud {
    /// An empty raster over (x min, x max, y min, y max).
    pub fn new(bounds: (f64, f64, f64, f64)) -> Cloud {
        let n = CLOUD_CELLS.0 * CLOUD_CELLS.1;
        Cloud {
            bounds,
            bits: vec![0; n.div_ceil(64)],
        }
    }

    fn cell(v: f64, lo: f64, hi: f64, n: usize) -> usize {
        if hi > lo {
            (((v - lo) / (hi - lo)) * n as f64).clamp(0.0, (n - 1) as f64) as usize
        } else {
            0
        }
    }

    /// Marks the cell of (`x`, `y`); non-finite points are left out.
    pub fn add(&mut self, x: f64, y: f64) {
        if !(x.is_finite() && y.is_finite()) {
            return;
        }
        let (x0, x1, y0, y1) = self.bounds;
        let i = Self::cell(x, x0, x1, CLOUD_CELLS.0) * CLOUD_CELLS.1
            + Self::cell(y, y0, y1, CLOUD_CELLS.1);
        if let Some(w) = self.bits.get_mut(i / 64) {
            *w |= 1 << (i % 64);
        }
    }

    /// The centre of every occupied cell, in cell order.
    pub fn dots(&self) -> Vec<(f64, f64)> {
        let (x0, x1, y0, y1) = self.bounds;
        let (nx, ny) = CLOUD_CELLS;
        let centre = |c: usize, lo: f64, hi: f64, n: usize| {
            if hi > lo {
                lo + (c as f64 + 0.5) * (hi - lo) / n as f64
            } else {
                lo
            }
        };
        (0..nx * ny)
            .filter(|i| self.bits[i / 64] >> (i % 64) & 1 == 1)
            .map(|i| (centre(i / ny, x0, x1, nx), centre(i % ny, y0, y1, ny)))
            .collect()
    }
}

/// Indices of the points on the Pareto front of (`x`, `y`), both to be small; points with a
/// non-finite coordinate are left out.
pub fn pareto_front(xy: &[(f64, f64)]) -> Vec<usize> {
    (0..xy.len())
        .filter(|&i| {
            let (xi, yi) = xy[i];
            xi.is_finite()
                && yi.is_finite()
                && !xy.iter().any(|&(xj, yj)| {
                    xj.is_finite() && yj.is_finite() && xj <= xi && yj <= yi && (xj < xi || yj < yi)
                })
        })
        .collect()
}

/// Both Pareto fronts of the completed shifts among `points` (in grid order).
pub fn fronts(points: &[Objectives]) -> Fronts {
    let mut f = Fronts::default();
    for (i, o) in points.iter().enumerate() {
        f.add(i, o);
    }
    f
}

/// `pareto.csv`: `front, point`, the settings, `x, y`.
pub fn pareto_csv(keys: &[String], points: &[Objectives]) -> String {
    fronts(points).csv(keys)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn objectives(i: usize) -> Objectives {
        // Few distinct values, so that ties and equal coordinates are common; every seventh
        // point did not complete.
        let v = |a: usize, m: usize| ((i * a) % m) as f64;
        let nan_if = |x: f64| if i % 7 == 3 { f64::NAN } else { x };
        Objectives {
            settings: vec![("k".into(), i as f64)],
            duration_s: nan_if(v(37, 13)),
            step_abs_nm: v(53, 11),
            rms_rel: v(29, 17),
        }
    }

    #[test]
    fn the_streamed_fronts_are_exactly_the_brute_force_fronts_in_grid_order() {
        let pts: Vec<Objectives> = (0..400).map(objectives).collect();
        let mut f = Fronts::default();
        for (i, o) in pts.iter().enumerate() {
            f.add(i, o);
        }
        let fronts = f.fronts();
        for front in &fronts {
            let xy: Vec<(f64, f64)> = pts.iter().map(|o| (o.duration_s, front.y_of(o))).collect();
            let got: Vec<usize> = front.points.iter().map(|p| p.index).collect();
            assert_eq!(got, pareto_front(&xy), "front {}", front.name);
            assert!(got.len() > 1, "a front of one point tests little");
        }
        // Ties: with 13 × 11 distinct pairs among 400 points, some front points repeat.
        let step = &fronts[0].points;
        assert!(
            step.windows(2)
                .any(|w| (w[0].x, w[0].y) == (w[1].x, w[1].y))
        );
    }

    #[test]
    fn the_cloud_marks_one_cell_a_distinct_place_and_ignores_non_finite_points() {
        let mut c = Cloud::new((0.0, 1.0, 0.0, 1.0));
        for _ in 0..1000 {
            c.add(0.5, 0.5);
        }
        c.add(0.0, 1.0);
        c.add(f64::NAN, 0.2);
        c.add(2.0, -1.0); // outside the bounds: clamped into the corner cell
        let dots = c.dots();
        assert_eq!(dots.len(), 3);
        let (cx, cy) = (1.0 / CLOUD_CELLS.0 as f64, 1.0 / CLOUD_CELLS.1 as f64);
        assert!(
            dots.iter()
                .any(|&(x, y)| (x - 0.5).abs() <= cx && (y - 0.5).abs() <= cy)
        );
    }

    #[test]
    fn the_pareto_front_is_exactly_the_non_dominated_points() {
        let xy = [
            (1.0, 5.0),
            (2.0, 2.0),
            (3.0, 1.0),
            (2.5, 2.5),
            (1.0, 6.0),
            (f64::NAN, 0.0),
            (4.0, 1.0),
        ];
        // (2.5, 2.5) is beaten by (2, 2); (1, 6) by (1, 5); (4, 1) by (3, 1); NaN is out.
        assert_eq!(pareto_front(&xy), vec![0, 1, 2]);
        // Brute force on a grid of random-ish points: each front point is undominated, each
        // other point dominated.
        let pts: Vec<(f64, f64)> = (0..200)
            .map(|i| (((i * 37) % 101) as f64, ((i * 53) % 97) as f64))
            .collect();
        let front = pareto_front(&pts);
        for (i, &(x, y)) in pts.iter().enumerate() {
            let dominated = pts
                .iter()
                .any(|&(a, b)| a <= x && b <= y && (a < x || b < y));
            assert_eq!(front.contains(&i), !dominated, "point {i}");
        }
    }
}
