// OMPL's C++ RRTstar on the thesis scenario under hapf's common functional
// (DESIGN.md section 8), for the side-by-side benchmark of issue 4.
//
// Built and run by experiments/peers/bench_rrt.sh (needs Debian's libompl-dev):
//     ompl_rrtstar_bench START_X START_Y SEED ITERATIONS
// prints one CSV line: start_x,start_y,seed,iterations,seconds,cost
// (seconds: wall time of `solve` only; cost: the planner's best cost).
//     ompl_rrtstar_bench --check
// prints the objective's cost of straight lines against their closed forms.
//
// Problem: the square [-5,5]^2 with disks (-2,0.5) r1.0, (0.5,2.5) r0.8,
// (2.5,-1.5) r1.0; goal p0 = (1,1) as a GoalState; beta = rho = u_max = 1.
// Planner: RRTstar with OMPL's defaults (k-nearest, rewire factor 1.1,
// range 0.2 x maximum extent, goal bias 0.05, delayed collision checking).
// Objective: motionCost is the exact segment integral J = int c(p) ds
// (a port of worker/src/cost.rs: the asinh closed form of int r ds, its
// h = 0 branch and 4-point Gauss-Legendre for short intervals, the split at
// the cap radius); stateCost 0; combineCosts is the default sum.
// Collision checks are exact (segment-disk distance, endpoints in the square,
// which is convex), no discretisation.
// Stop: after exactly ITERATIONS loop iterations of RRTstar::solve (the
// termination condition reads RRTstar::numIterations(), which solve
// increments once per sample, rejected samples included).

#include <ompl/base/MotionValidator.h>
#include <ompl/base/OptimizationObjective.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/goals/GoalState.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace
{
    const double GOAL[2] = {1.0, 1.0};
    const double DISKS[3][3] = {{-2.0, 0.5, 1.0}, {0.5, 2.5, 0.8}, {2.5, -1.5, 1.0}};
    const double LO = -5.0, HI = 5.0;

    // ---- the functional (port of worker/src/cost.rs, Quadratic) ----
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

    const double *xy(const ob::State *s)
    {
        return s->as<ob::RealVectorStateSpace::StateType>()->values;
    }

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

    // ---- exact collision checks (as hapf's Workspace::segment_is_free) ----
    bool in_square(const double *p)
    {
        return p[0] > LO && p[0] < HI && p[1] > LO && p[1] < HI;
    }

    double point_segment_distance(const double *p, const double *a, const double *b)
    {
        double dx = b[0] - a[0], dy = b[1] - a[1];
        double l2 = dx * dx + dy * dy;
        if (l2 == 0.0)
            return std::hypot(p[0] - a[0], p[1] - a[1]);
        double t = ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2;
        t = std::min(1.0, std::max(0.0, t));
        return std::hypot(p[0] - (a[0] + t * dx), p[1] - (a[1] + t * dy));
    }

    bool segment_free(const double *a, const double *b)
    {
        if (!in_square(a) || !in_square(b))  // the square is convex
            return false;
        for (const auto &d : DISKS)
            if (point_segment_distance(d, a, b) <= d[2])
                return false;
        return true;
    }

    bool point_free(const double *p)
    {
        return segment_free(p, p);
    }

    class ExactMotionValidator : public ob::MotionValidator
    {
    public:
        explicit ExactMotionValidator(const ob::SpaceInformationPtr &si) : ob::MotionValidator(si)
        {
        }
        bool checkMotion(const ob::State *s1, const ob::State *s2) const override
        {
            if (track_)
                longest_ = std::max(longest_, si_->distance(s1, s2));
            bool ok = segment_free(xy(s1), xy(s2));
            if (ok)
                ++valid_;
            else
                ++invalid_;
            return ok;
        }
        bool checkMotion(const ob::State *s1, const ob::State *s2,
                         std::pair<ob::State *, double> &lastValid) const override
        {
            // Not used by RRTstar; report no progress on failure.
            bool ok = checkMotion(s1, s2);
            if (!ok)
            {
                if (lastValid.first != nullptr)
                    si_->copyState(lastValid.first, s1);
                lastValid.second = 0.0;
            }
            return ok;
        }
        /// The longest motion ever checked (to see whether RRTstar connects
        /// k-nearest neighbours farther than its range).
        mutable double longest_ = 0.0;
        bool track_ = false;  // only in --check: keeps the benchmark's hot path lean
    };

    struct Problem
    {
        ob::SpaceInformationPtr si;
        ob::ProblemDefinitionPtr pdef;
    };

    Problem make_problem(double sx, double sy)
    {
        auto space = std::make_shared<ob::RealVectorStateSpace>(2);
        space->setBounds(LO, HI);
        auto si = std::make_shared<ob::SpaceInformation>(space);
        si->setStateValidityChecker([](const ob::State *s) { return point_free(xy(s)); });
        si->setMotionValidator(std::make_shared<ExactMotionValidator>(si));
        si->setup();

        ob::ScopedState<ob::RealVectorStateSpace> start(space), goal(space);
        start[0] = sx;
        start[1] = sy;
        goal[0] = GOAL[0];
        goal[1] = GOAL[1];
        auto pdef = std::make_shared<ob::ProblemDefinition>(si);
        pdef->addStartState(start);
        auto gs = std::make_shared<ob::GoalState>(si);
        gs->setState(goal);
        gs->setThreshold(1e-9);
        pdef->setGoal(gs);
        pdef->setOptimizationObjective(std::make_shared<SegmentObjective>(si, Quadratic(1.0, 1.0, 1.0)));
        return {si, pdef};
    }

    // Exposes how many goal vertices RRTstar added (OMPL samples the goal only
    // until GoalState::maxSampleCount() = 1 goal vertex is in the tree).
    struct CountingRRTstar : og::RRTstar
    {
        using og::RRTstar::RRTstar;
        std::size_t goalVertices() const
        {
            return goalMotions_.size();
        }
    };

    int check()
    {
        ompl::RNG::setSeed(1);
        // Straight lines against closed forms: (1,-4)->(1,1) costs 139/3 (R = 5,
        // u = 1); uncapped free space costs r^2 (needs u = inf).
        Problem p = make_problem(1.0, -4.0);
        auto obj = p.pdef->getOptimizationObjective();
        ob::ScopedState<ob::RealVectorStateSpace> a(p.si), b(p.si);
        a[0] = 1.0;
        a[1] = -4.0;
        b[0] = 1.0;
        b[1] = 1.0;
        double j = obj->motionCost(a.get(), b.get()).value();
        double jr = obj->motionCost(b.get(), a.get()).value();
        std::printf("motionCost (1,-4)->(1,1) = %.12f, reversed %.12f, closed form 139/3 = %.12f\n", j, jr,
                    139.0 / 3.0);
        Quadratic nocap(1.0, 1.0, std::numeric_limits<double>::infinity());
        double s[2] = {-4.0, 0.0};
        double jn = nocap.segment(s, GOAL);
        std::printf("uncapped (-4,0)->(1,1) = %.12f, closed form r^2 = %.12f\n", jn, 26.0);
        // One RRTstar run from (1,-4): the straight line is free, so the best
        // cost approaches 139/3 from above.
        auto planner = std::make_shared<CountingRRTstar>(p.si);
        planner->setProblemDefinition(p.pdef);
        planner->setup();
        auto mv = std::static_pointer_cast<ExactMotionValidator>(p.si->getMotionValidator());
        mv->track_ = true;
        std::printf("range %.6f (0.2 x extent %.6f), goal bias %.3f, rewire factor %.2f, k-nearest %d, delayCC %d\n",
                    planner->getRange(), p.si->getMaximumExtent(), planner->getGoalBias(), planner->getRewireFactor(),
                    (int)planner->getKNearest(), (int)planner->getDelayCC());
        ob::PlannerTerminationCondition ptc([&planner] { return planner->numIterations() >= 2000; });
        planner->solve(ptc);
        std::printf("2000 iterations from (1,-4): best cost %.9f, longest motion checked %.6f (range %.6f), "
                    "%zu goal vertex(es), %u iterations\n",
                    planner->bestCost().value(), mv->longest_, planner->getRange(), planner->goalVertices(),
                    planner->numIterations());
        bool ok = std::fabs(j - 139.0 / 3.0) < 1e-12 && std::fabs(jr - j) < 1e-12 && std::fabs(jn - 26.0) < 1e-12;
        std::printf("%s\n", ok ? "OK" : "MISMATCH");
        return ok ? 0 : 1;
    }
}  // namespace

int main(int argc, char **argv)
{
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
    if (argc == 2 && std::strcmp(argv[1], "--check") == 0)
        return check();
    if (argc != 5)
    {
        std::fprintf(stderr, "usage: %s START_X START_Y SEED ITERATIONS | --check\n", argv[0]);
        return 2;
    }
    double sx = std::atof(argv[1]), sy = std::atof(argv[2]);
    unsigned long seed = std::strtoul(argv[3], nullptr, 10);
    unsigned int n = (unsigned int)std::strtoul(argv[4], nullptr, 10);
    ompl::RNG::setSeed(seed);  // before any sampler or planner exists

    Problem p = make_problem(sx, sy);
    auto planner = std::make_shared<og::RRTstar>(p.si);
    planner->setProblemDefinition(p.pdef);
    planner->setup();
    og::RRTstar *raw = planner.get();
    ob::PlannerTerminationCondition ptc([raw, n] { return raw->numIterations() >= n; });

    auto t0 = std::chrono::steady_clock::now();
    ob::PlannerStatus status = planner->solve(ptc);
    double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    double cost = (status == ob::PlannerStatus::EXACT_SOLUTION) ? planner->bestCost().value()
                                                                : std::numeric_limits<double>::infinity();
    std::printf("%g,%g,%lu,%u,%.6f,%.9f\n", sx, sy, seed, raw->numIterations(), secs, cost);
    return 0;
}
