//! The field's speed factor τ(p) (thesis eq. 3.3; DESIGN.md sections 4 and
//! 16): the positive scalar that multiplies every column of g(p), and so
//! every velocity the controller class can make.
//!
//! Both rules are a product over the plane images V_0 (the goal) and
//! V_1..V_M (the obstacles) of one factor each, times a far-field factor:
//!
//! `τ(p) = φ(f) · Π_{i=0..M} tanh(|f(p) − V_i|² / s_i²)`,
//!
//! - the thesis's rule ([`Tau::Thesis`]): s_i = 1 for every image, φ = 1;
//! - the scaled rule ([`Tau::Scaled`], the default): s_i = min(1, δ_i/2),
//!   δ_i = min_{j≠i} |V_i − V_j|, the distance from V_i to its nearest
//!   other image, and φ(f) = (1 + |f|²)^{3/2}.
//!
//! Why the scales (issue 28): with the absolute scale 1, OMPL's 70-circle
//! problem, whose closest images are 0.04 apart and whose median |V| is
//! 0.6, gives obstacle factors whose product is 6e-25 at a start, and the
//! field never moves. With s_j ≤ δ_j/2, the factor of image j is at least
//! tanh(1) ≈ 0.76 wherever |f − V_j| ≥ s_j, so at every other image, and at
//! least tanh(4) ≈ 0.9993 two of its own scales away from V_j: each factor
//! is about 1 except near its own image, where it still vanishes like
//! |f − V_j|²/s_j², as the thesis's does.
//!
//! Why φ: the outer boundary maps to infinity in the plane, and there the
//! workspace speed falls like |f|⁻³ (J_v⁻¹ shrinks radial motion by about
//! 1/(2|f|²) and tangential by 1/|f|, and the plane field is O(1/|f|)), so
//! a field that starts near the outer wall crawls along it to the time
//! limit. φ undoes that decay; α(p) then still bounds the harmonic
//! controller's speed by ū (thesis eq. 3.13 holds for any τ).
//!
//! τ is a common positive factor of every column, so it reparametrises
//! time along the flow of any fixed gains and leaves the direction of the
//! velocity alone; the safety lemma (docs/circulation_safety.md), which is
//! stated on ḟ/τ, holds for either rule (docs/tau_scaled.md). What changes
//! is |u|, through τ and through α(p) = ū/(√(M+1)·√(‖P‖_F² + 1)).

use hapf_proto::job::Tau as Rule;
use nalgebra::Vector2;

/// τ of one controller: the rule and one scale per image, fixed once the
/// images (and so the goal's image) are known.
#[derive(Debug, Clone, PartialEq)]
pub struct Tau {
    rule: Rule,
    /// 1/s_i² per image V_0..V_M.
    inv_s2: Vec<f64>,
}

impl Tau {
    /// The thesis's τ over `n` images (every s_i = 1).
    pub fn thesis(n: usize) -> Tau {
        Tau { rule: Rule::Thesis, inv_s2: vec![1.0; n] }
    }

    /// τ of `rule` for the images V_0..V_M.
    pub fn new(rule: Rule, images: &[Vector2<f64>]) -> Tau {
        match rule {
            Rule::Thesis => Tau::thesis(images.len()),
            Rule::Scaled => Tau { rule, inv_s2: scales(images).iter().map(|s| 1.0 / (s * s)).collect() },
        }
    }

    pub fn rule(&self) -> Rule {
        self.rule
    }

    /// s_i of each image.
    pub fn scales(&self) -> Vec<f64> {
        self.inv_s2.iter().map(|x| 1.0 / x.sqrt()).collect()
    }

    /// τ(p) at the plane point f.
    pub fn at(&self, f: Vector2<f64>, images: &[Vector2<f64>]) -> f64 {
        let product: f64 = images.iter().zip(&self.inv_s2).map(|(v, w)| ((f - v).norm_squared() * w).tanh()).product();
        product * self.far(f)
    }

    /// The far-field factor: 1 for the thesis's rule, (1 + |f|²)^{3/2} for
    /// the scaled one, which undoes the |f|⁻³ at which J_f⁻¹ (through
    /// J_v⁻¹) and the plane field's 1/|f| crush the speed near the outer
    /// boundary, where f runs to infinity.
    fn far(&self, f: Vector2<f64>) -> f64 {
        match self.rule {
            Rule::Thesis => 1.0,
            Rule::Scaled => (1.0 + f.norm_squared()).powf(1.5),
        }
    }

    /// τ(p)/|f − V_i|² for each i, as (Π_{l≠i} tanh(d_l²/s_l²)) ·
    /// (tanh(d_i²/s_i²)/(d_i²/s_i²)) / s_i², which is finite even at
    /// f = V_i (where d_i = |f − V_i| = 0, the limit being the product of
    /// the others over s_i²). With s_i = 1 this is the thesis's arithmetic
    /// exactly (multiplying by 1.0 is exact).
    ///
    /// The products of the others are taken directly, in image order, for
    /// up to [`DIRECT_PRODUCTS`] images (the thesis's arithmetic: its rows
    /// stay bit for bit), and from prefix and suffix products above that,
    /// O(M) instead of O(M²) (400 obstacles: 160,000 multiplications a
    /// frame otherwise).
    pub fn over_d2(&self, f: Vector2<f64>, images: &[Vector2<f64>]) -> Vec<f64> {
        let x: Vec<f64> = images.iter().zip(&self.inv_s2).map(|(v, w)| (f - v).norm_squared() * w).collect();
        let th: Vec<f64> = x.iter().map(|x| x.tanh()).collect();
        let n = images.len();
        let others: Vec<f64> = if n <= DIRECT_PRODUCTS {
            (0..n).map(|i| th.iter().enumerate().filter(|(l, _)| *l != i).map(|(_, t)| t).product()).collect()
        } else {
            // suffix[i] = Π_{l>i} th_l; the prefix is carried along.
            let mut suffix = vec![1.0; n];
            for i in (0..n - 1).rev() {
                suffix[i] = suffix[i + 1] * th[i + 1];
            }
            let mut prefix = 1.0;
            (0..n)
                .map(|i| {
                    let o = prefix * suffix[i];
                    prefix *= th[i];
                    o
                })
                .collect()
        };
        let far = self.far(f);
        (0..n).map(|i| others[i] * tanh_ratio(x[i]) * self.inv_s2[i] * far).collect()
    }
}

/// Up to this many images, [`Tau::over_d2`] multiplies the others directly.
pub const DIRECT_PRODUCTS: usize = 16;

/// s_i = min(1, δ_i/2), δ_i the distance from V_i to the nearest other
/// image (∞ for a lone goal image, so s = 1).
pub fn scales(images: &[Vector2<f64>]) -> Vec<f64> {
    (0..images.len())
        .map(|i| {
            let delta = images
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, v)| (images[i] - v).norm())
                .fold(f64::INFINITY, f64::min);
            (0.5 * delta).min(1.0)
        })
        .collect()
}

/// tanh(x)/x, with its limit 1 at x = 0 (no 0/0 at the goal).
fn tanh_ratio(x: f64) -> f64 {
    if x < 1e-4 {
        1.0 - x * x / 3.0
    } else {
        x.tanh() / x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn crowd() -> Vec<Vector2<f64>> {
        // A goal image and 30 obstacle images 0.05 apart on a line, like
        // OMPL's crowded plane: the thesis's τ underflows between them.
        let mut v = vec![Vector2::new(0.0, 1.0)];
        v.extend((0..30).map(|i| Vector2::new(-0.75 + 0.05 * i as f64, 0.0)));
        v
    }

    #[test]
    fn scales_are_half_the_nearest_spacing_capped_at_one() {
        let s = scales(&crowd());
        assert!((s[0] - 0.5).abs() < 1e-15, "goal: nearest image 1 away: {}", s[0]);
        assert!(s[1..].iter().all(|s| (s - 0.025).abs() < 1e-12));
        let far = [Vector2::new(0.0, 0.0), Vector2::new(3.0, 0.0), Vector2::new(0.0, -2.5)];
        assert_eq!(scales(&far), vec![1.0, 1.0, 1.0]);
        assert_eq!(scales(&[Vector2::new(0.3, 0.4)]), vec![1.0]);
    }

    #[test]
    fn scaled_is_the_thesis_tau_times_the_far_factor_when_images_are_two_apart() {
        let far = [Vector2::new(0.0, 0.0), Vector2::new(3.0, 0.0), Vector2::new(0.0, -2.5)];
        let (a, b) = (Tau::new(Rule::Scaled, &far), Tau::thesis(3));
        assert_eq!(a.scales(), vec![1.0, 1.0, 1.0]);
        for f in [Vector2::new(0.1, 0.2), Vector2::new(2.9, 0.01), Vector2::new(-4.0, 7.0), far[1]] {
            let phi = (1.0 + f.norm_squared()).powf(1.5);
            assert!((a.at(f, &far) - phi * b.at(f, &far)).abs() <= 1e-14 * phi);
            for (x, y) in a.over_d2(f, &far).iter().zip(b.over_d2(f, &far)) {
                assert!((x - phi * y).abs() <= 1e-14 * (phi * y).abs());
            }
        }
    }

    #[test]
    fn the_far_factor_undoes_the_cubic_decay_of_the_plane_speed() {
        // On the bare disk map, |u| of the harmonic field near |q| → 1 falls
        // like (1 − |q|)³ under the thesis's τ and stays of order one under
        // the scaled one: checked through φ(f)·(1 − |q|²)³ ≈ const.
        for r in [0.9f64, 0.99, 0.999] {
            let f = Vector2::new(r / (1.0 - r * r), 0.0);
            let phi = (1.0 + f.norm_squared()).powf(1.5);
            let decay = (1.0 - r * r).powi(3);
            assert!((phi * decay - 1.0).abs() < 0.35, "r = {r}: φ·(1 − r²)³ = {}", phi * decay);
        }
    }

    #[test]
    fn thesis_tau_underflows_in_a_crowd_where_the_scaled_one_stays_order_one() {
        let im = crowd();
        // Half a spacing above the row of images, midway between two.
        let f = Vector2::new(-0.75 + 0.05 * 14.5, 0.025);
        let thesis = Tau::thesis(im.len()).at(f, &im);
        let scaled = Tau::new(Rule::Scaled, &im).at(f, &im);
        assert!(thesis < 1e-20, "thesis τ = {thesis:e}");
        assert!(scaled > 0.2, "scaled τ = {scaled}");
        // Each factor of an image other than the nearest two is ≈ 1.
        let t = Tau::new(Rule::Scaled, &im);
        let s = t.scales();
        let far_factor = ((f - im[1]).norm_squared() / (s[1] * s[1])).tanh();
        assert!(far_factor > 1.0 - 1e-12);
    }

    #[test]
    fn tau_vanishes_quadratically_at_each_image_and_is_positive_elsewhere() {
        let im = crowd();
        let t = Tau::new(Rule::Scaled, &im);
        let s = t.scales();
        for i in [0, 1, 15, 30] {
            assert_eq!(t.at(im[i], &im), 0.0);
            // τ/d_i² tends to (Π_{l≠i} factor_l)/s_i² as d_i → 0.
            let e = 1e-6 * s[i];
            let f = im[i] + Vector2::new(e, 0.0);
            let ratio = t.at(f, &im) / (e * e);
            let limit = t.over_d2(im[i], &im)[i];
            assert!(limit > 0.0 && (ratio / limit - 1.0).abs() < 1e-6, "i = {i}: {ratio} vs {limit}");
        }
        for f in [Vector2::new(0.013, 0.007), Vector2::new(5.0, -3.0), Vector2::new(-0.7, 0.5)] {
            assert!(t.at(f, &im) > 0.0);
        }
    }

    #[test]
    fn prefix_suffix_products_equal_the_direct_ones() {
        let im = crowd();
        assert!(im.len() > DIRECT_PRODUCTS);
        let t = Tau::new(Rule::Scaled, &im);
        for f in [Vector2::new(0.013, 0.007), im[7], Vector2::new(-0.7, 0.5)] {
            let x: Vec<f64> = im.iter().zip(t.scales()).map(|(v, s)| (f - v).norm_squared() / (s * s)).collect();
            for (i, got) in t.over_d2(f, &im).iter().enumerate() {
                let others: f64 = (0..im.len()).filter(|l| *l != i).map(|l| x[l].tanh()).product();
                let want = others * tanh_ratio(x[i]) / (t.scales()[i] * t.scales()[i]) * (1.0 + f.norm_squared()).powf(1.5);
                assert!((got - want).abs() <= 1e-12 * want.abs(), "i = {i}: {got} vs {want}");
            }
        }
    }

    #[test]
    fn over_d2_is_tau_divided_by_each_squared_distance() {
        let im = crowd();
        for rule in [Rule::Thesis, Rule::Scaled] {
            let t = Tau::new(rule, &im);
            let f = Vector2::new(0.31, 0.43);
            let tau = t.at(f, &im);
            for (i, x) in t.over_d2(f, &im).iter().enumerate() {
                let want = tau / (f - im[i]).norm_squared();
                assert!((x - want).abs() <= 1e-12 * want.abs() + 1e-300, "{rule:?} i = {i}: {x} vs {want}");
            }
        }
    }
}
