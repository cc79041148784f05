// OMPL's C++ RRTstar on the thesis scenario under hapf's common functional
// (DESIGN.md section 8), for the side-by-side benchmark of issue 4.
//
// Built and run by experiments/peers/bench_rrt.sh (needs Debian's libompl-dev):
//     ompl_rrtstar_bench START_X START_Y SEED ITERATIONS
// prints one CSV line: start_x,start_y,seed,iterations,seconds,cost
// (seconds: wall time of `solve` only; cost: the planner's best cost).
//     ompl_rrtstar_bench --check
// prints the objective's cost of straight lines against their closed forms.
//     ompl_rrtstar_bench --circles DIR QUERY SEED ITERATIONS
// runs OMPL's circles problem (ompl_circles_problem.h, DIR the fixtures
// directory) under PathLengthOptimizationObjective from query QUERY's start
// to its goal and prints query,start_x,start_y,goal_x,goal_y,seed,iterations,seconds,cost
//     ompl_rrtstar_bench --circles-check DIR
// prints the circles scene (bounds, disks, queries) read from DIR.
//
// Problem, objective and exact collision checks: ompl_thesis_problem.h and
// ompl_circles_problem.h (on ompl_problem.h; shared with the PRMstar benchmark).
// Planner: RRTstar with OMPL's defaults (k-nearest, rewire factor 1.1,
// range 0.2 x maximum extent, goal bias 0.05, delayed collision checking).
// Stop: after exactly ITERATIONS loop iterations of RRTstar::solve (the
// termination condition reads RRTstar::numIterations(), which solve
// increments once per sample, rejected samples included).

#include "ompl_circles_problem.h"
#include "ompl_thesis_problem.h"

#include <ompl/base/PlannerTerminationCondition.h>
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
#include <string>

namespace og = ompl::geometric;
using namespace thesis;

namespace
{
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

struct Run
{
    unsigned int iterations;
    double seconds, cost;
};

// RRTstar with OMPL's defaults on `p` for exactly `n` iterations of solve.
Run run_rrtstar(const Problem &p, unsigned int n)
{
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
    return {raw->numIterations(), secs, cost};
}

int circles_check(const std::string &dir)
{
    auto scene = circles::load_scene(dir);
    auto queries = circles::load_queries(dir);
    std::printf("circles: %zu disks, bounds [%g, %g] x [%g, %g] (margin %g), %zu queries; query 0 (%g,%g)->(%g,%g)\n",
                scene->disks.size(), scene->lo[0], scene->hi[0], scene->lo[1], scene->hi[1], circles::MARGIN,
                queries.size(), queries[0].start[0], queries[0].start[1], queries[0].goal[0], queries[0].goal[1]);
    for (std::size_t i = 0; i < queries.size(); ++i)
        if (!scene->point_free(queries[i].start) || !scene->point_free(queries[i].goal))
            std::printf("query %zu: start or goal not free\n", i);
    return 0;
}

int main(int argc, char **argv)
{
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
    if (argc == 2 && std::strcmp(argv[1], "--check") == 0)
        return check();
    if (argc == 3 && std::strcmp(argv[1], "--circles-check") == 0)
        return circles_check(argv[2]);
    if (argc == 6 && std::strcmp(argv[1], "--circles") == 0)
    {
        auto scene = circles::load_scene(argv[2]);
        auto queries = circles::load_queries(argv[2]);
        std::size_t qi = std::strtoul(argv[3], nullptr, 10);
        unsigned long seed = std::strtoul(argv[4], nullptr, 10);
        unsigned int n = (unsigned int)std::strtoul(argv[5], nullptr, 10);
        if (qi >= queries.size())
        {
            std::fprintf(stderr, "query %zu out of range (%zu queries)\n", qi, queries.size());
            return 2;
        }
        ompl::RNG::setSeed(seed);  // before any sampler or planner exists
        const circles::Query &q = queries[qi];
        Run r = run_rrtstar(circles::make_problem(scene, q), n);
        std::printf("%zu,%g,%g,%g,%g,%lu,%u,%.6f,%.9f\n", qi, q.start[0], q.start[1], q.goal[0], q.goal[1], seed,
                    r.iterations, r.seconds, r.cost);
        return 0;
    }
    if (argc != 5)
    {
        std::fprintf(stderr,
                     "usage: %s START_X START_Y SEED ITERATIONS | --check | --circles DIR QUERY SEED ITERATIONS | "
                     "--circles-check DIR\n",
                     argv[0]);
        return 2;
    }
    double sx = std::atof(argv[1]), sy = std::atof(argv[2]);
    unsigned long seed = std::strtoul(argv[3], nullptr, 10);
    unsigned int n = (unsigned int)std::strtoul(argv[4], nullptr, 10);
    ompl::RNG::setSeed(seed);  // before any sampler or planner exists

    Run r = run_rrtstar(make_problem(sx, sy), n);
    std::printf("%g,%g,%lu,%u,%.6f,%.9f\n", sx, sy, seed, r.iterations, r.seconds, r.cost);
    return 0;
}
