// The thesis scenario under hapf's common functional as an OMPL problem,
// shared by the peer benchmarks (ompl_rrtstar_bench.cpp, ompl_prmstar_bench.cpp):
// the same state space, validity checker, motion validator and objective for
// every OMPL planner compared against hapf.
//
// Problem: the square [-5,5]^2 with disks (-2,0.5) r1.0, (0.5,2.5) r0.8,
// (2.5,-1.5) r1.0; goal p0 = (1,1) as a GoalState; beta = rho = u_max = 1.
// Objective: motionCost is the exact segment integral J = int c(p) ds
// (a port of algorithms/src/cost.rs: the asinh closed form of int r ds, its
// h = 0 branch and 4-point Gauss-Legendre for short intervals, the split at
// the cap radius); stateCost 0; combineCosts is the default sum.
// Collision checks are exact (ompl_problem.h, shared with the circles
// problem), no discretisation.
#pragma once

#include "ompl_problem.h"

#include <limits>

namespace ob = ompl::base;

namespace thesis
{
    using peers::ExactMotionValidator;
    using peers::Problem;
    using peers::xy;

    const double GOAL[2] = {1.0, 1.0};
    const double DISKS[3][3] = {{-2.0, 0.5, 1.0}, {0.5, 2.5, 0.8}, {2.5, -1.5, 1.0}};
    const double LO = -5.0, HI = 5.0;

    // ---- the functional (port of algorithms/src/cost.rs, Quadratic) ----
    struct Quadratic
    {
        double beta, rho, u_max, two_sqrt_br, r_cap;
        Quadratic(double b, double r, double u)
          : beta(b), rho(r), u_max(u), two_sqrt_br(2.0 * std::sqrt(b * r)),
            r_cap(b > 0.0 ? u * std::sqrt(r / b) : std::numeric_limits<double>::infinity())
        {
        }

        static double gauss_legendre_4_r(double a, double b, double h)
        {
            const double X[2] = {0.3399810435848563, 0.8611363115940526};
            const double W[2] = {0.6521451548625461, 0.3478548451374539};
            double m = 0.5 * (a + b), r = 0.5 * (b - a), s = 0.0;
            for (int k = 0; k < 2; ++k)
                s += W[k] * (std::hypot(m - r * X[k], h) + std::hypot(m + r * X[k], h));
            return s * r;
        }

        // int_lo^hi sqrt(t^2 + h^2) dt
        static double integral_of_r(double lo, double hi, double h)
        {
            double len = hi - lo;
            if (len <= 0.0)
                return 0.0;
            double mid = 0.5 * (lo + hi);
            double r_mid = std::hypot(mid, h);
            if (len < 1e-2 * r_mid)
                return gauss_legendre_4_r(lo, hi, h);
            if (h * h == 0.0)
                return 0.5 * (hi * std::fabs(hi) - lo * std::fabs(lo));
            auto f = [h](double t) { return 0.5 * (t * std::hypot(t, h) + h * h * std::asinh(t / h)); };
            return f(hi) - f(lo);
        }

        // int (beta r^2/u + rho u) dt over [lo, hi], r^2 = t^2 + h^2
        double capped_integral(double lo, double hi, double h) const
        {
            if (hi <= lo)
                return 0.0;
            double len = hi - lo;
            double int_r2 = len * (lo * lo + lo * hi + hi * hi) / 3.0 + h * h * len;
            return beta * int_r2 / u_max + rho * u_max * len;
        }

        double line_integral(double lo, double hi, double h) const
        {
            double total = 0.0;
            if (h < r_cap)
            {
                double tc = std::sqrt(r_cap * r_cap - h * h);
                double a = std::max(lo, -tc), b = std::min(hi, tc);
                if (b > a)
                {
                    total += two_sqrt_br * integral_of_r(a, b, h);
                    total += capped_integral(lo, std::min(hi, a), h);
                    total += capped_integral(std::max(lo, b), hi, h);
                    return total;
                }
            }
            return capped_integral(lo, hi, h);
        }

        double segment(const double *a, const double *b) const
        {
            double dx = b[0] - a[0], dy = b[1] - a[1];
            double len = std::hypot(dx, dy);
            if (len == 0.0)
                return 0.0;
            double ex = dx / len, ey = dy / len;
            double px = a[0] - GOAL[0], py = a[1] - GOAL[1];
            double t1 = px * ex + py * ey;
            double h = std::fabs(ex * py - ey * px);
            return line_integral(t1, t1 + len, h);
        }
    };

    class SegmentObjective : public ob::OptimizationObjective
    {
    public:
        SegmentObjective(const ob::SpaceInformationPtr &si, Quadratic q) : ob::OptimizationObjective(si), q_(q)
        {
            description_ = "hapf J_path";
            setCostThreshold(ob::Cost(-std::numeric_limits<double>::infinity()));  // never "satisfied"
        }
        ob::Cost stateCost(const ob::State *) const override
        {
            return ob::Cost(0.0);
        }
        ob::Cost motionCost(const ob::State *s1, const ob::State *s2) const override
        {
            return ob::Cost(q_.segment(xy(s1), xy(s2)));
        }

    private:
        Quadratic q_;
    };

    inline std::shared_ptr<const peers::Scene> scene()
    {
        static const auto s = std::make_shared<const peers::Scene>(peers::Scene{
            {LO, LO}, {HI, HI}, {{DISKS[0][0], DISKS[0][1], DISKS[0][2]}, {DISKS[1][0], DISKS[1][1], DISKS[1][2]},
                                 {DISKS[2][0], DISKS[2][1], DISKS[2][2]}}});
        return s;
    }

    inline Problem make_problem(double sx, double sy)
    {
        const double start[2] = {sx, sy};
        return peers::make_problem(scene(), start, GOAL, [](const ob::SpaceInformationPtr &si) {
            return std::make_shared<SegmentObjective>(si, Quadratic(1.0, 1.0, 1.0));
        });
    }

}  // namespace thesis
