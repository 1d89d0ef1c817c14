//! The (A, τ) layout of one slice of points: the distinct amplitudes and
//! hold times, sorted, and the point at each cell.

use super::aggregate::PointAgg;

/// Relative tolerance for "the same A (or τ)".
const TOL: f64 = 1e-9;

pub fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= TOL * a.abs().max(b.abs()).max(1.0)
}

/// Distinct values, ascending.
pub fn distinct(values: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = values.filter(|x| !x.is_nan()).collect();
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| same(*a, *b));
    v
}

/// Points laid out over (A, τ).
pub struct Grid<'a> {
    pub amps: Vec<f64>,
    pub taus: Vec<f64>,
    /// `[tau index][amp index]`.
    cells: Vec<Vec<Option<&'a PointAgg>>>,
}

impl<'a> Grid<'a> {
    pub fn new(points: &[&'a PointAgg]) -> Grid<'a> {
        let amps = distinct(points.iter().map(|p| p.amplitude));
        let taus = distinct(points.iter().map(|p| p.tau));
        let mut cells = vec![vec![None; amps.len()]; taus.len()];
        for p in points {
            let ia = amps.iter().position(|a| same(*a, p.amplitude));
            let it = taus.iter().position(|t| same(*t, p.tau));
            if let (Some(ia), Some(it)) = (ia, it) {
                cells[it][ia].get_or_insert(*p);
            }
        }
        Grid { amps, taus, cells }
    }

    pub fn get(&self, ia: usize, it: usize) -> Option<&'a PointAgg> {
        self.cells
            .get(it)
            .and_then(|row| row.get(ia))
            .copied()
            .flatten()
    }

    /// Every occupied cell as (amp index, tau index, point).
    pub fn cells(&self) -> impl Iterator<Item = (usize, usize, &'a PointAgg)> + '_ {
        self.cells.iter().enumerate().flat_map(|(it, row)| {
            row.iter()
                .enumerate()
                .filter_map(move |(ia, p)| p.map(|p| (ia, it, p)))
        })
    }

    /// Index of the τ value equal to `tau`.
    pub fn tau_index(&self, tau: f64) -> Option<usize> {
        self.taus.iter().position(|t| same(*t, tau))
    }

    /// A matrix `[tau][amp]` of `f` at each cell (NaN where no point).
    pub fn matrix(&self, f: impl Fn(&PointAgg) -> f64) -> Vec<Vec<f64>> {
        (0..self.taus.len())
            .map(|it| {
                (0..self.amps.len())
                    .map(|ia| self.get(ia, it).map_or(f64::NAN, &f))
                    .collect()
            })
            .collect()
    }
}

/// Short text for an axis value: `0.125`, `1`, `6`.
pub fn num(x: f64) -> String {
    if x == x.round() && x.abs() < 1e15 {
        format!("{}", x as i64)
    } else {
        format!("{x}")
    }
}
