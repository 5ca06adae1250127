//! TEMPORARY consistency checks.
extern crate std;
use std::vec::Vec;
use std::vec;
use super::super::linalg::Triplets;

fn lcg(s: &mut u64) -> f64 {
    *s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    ((*s >> 11) as f64) / ((1u64 << 53) as f64)
}

#[test]
fn both_matches_naive() {
    let mut seed = 7u64;
    for trial in 0..50 {
        let (m, n) = (7, 5);
        let mut trip: Vec<(u32, u32, f64)> = Vec::new();
        for r in 0..m { for c in 0..n { if lcg(&mut seed) < 0.5 { trip.push((r, c, lcg(&mut seed) - 0.5)); } } }
        // shuffle partially
        if trial % 2 == 0 { trip.sort_by_key(|t| (t.1, t.0)); } else { for i in 0..trip.len() { let j = (lcg(&mut seed) * trip.len() as f64) as usize; trip.swap(i, j.min(trip.len()-1)); } }
        let row: Vec<u32> = trip.iter().map(|t| t.0).collect();
        let col: Vec<u32> = trip.iter().map(|t| t.1).collect();
        let val: Vec<f64> = trip.iter().map(|t| t.2).collect();
        let a = Triplets { row: &row, col: &col, val: &val };
        let xr: Vec<f64> = (0..m).map(|_| lcg(&mut seed)).collect();
        let xc: Vec<f64> = (0..n).map(|_| lcg(&mut seed)).collect();
        let mut yc = vec![1.0; n as usize];
        let mut yr = vec![2.0; m as usize];
        a.both::<true>(&mut yc, &xr, &mut yr, &xc);
        let mut ycn = vec![1.0; n as usize];
        let mut yrn = vec![2.0; m as usize];
        for &(r, c, v) in &trip { ycn[c as usize] -= v * xr[r as usize]; yrn[r as usize] -= v * xc[c as usize]; }
        for (a, b) in yc.iter().zip(&ycn).chain(yr.iter().zip(&yrn)) { assert!((a - b).abs() < 1e-12, "{trial}: {a} {b}"); }
    }
}
