// OMPL's C++ PRMstar on the thesis scenario under hapf's common functional
// (DESIGN.md sections 8 and 15), the peer of hapf's `prm_star` (issue 18).
//
// Built and run by experiments/peers/bench_prm.sh (needs Debian's libompl-dev):
//     ompl_prmstar_bench START_X START_Y SEED MILESTONES
// prints one CSV line: start_x,start_y,seed,milestones,build_seconds,query_seconds,cost,edges
// - build_seconds: wall time of growing the roadmap to exactly MILESTONES
//   milestones (PRM::growRoadmap: uniform valid samples, each joined to its
//   KStarStrategy neighbours, k = ceil((e + e/d) ln n), n counting the new
//   milestone, every pair accepted by the connection filter, every motion
//   checked and costed as it is added);
// - query_seconds: adding the goal, then the start, as milestones (the same
//   k rule) and OMPL's A* between them (PRM::maybeConstructSolution; the
//   objective has no heuristic, so it is a Dijkstra);
// - cost: the solution path's cost under the objective (inf without one);
// - edges: the roadmap's edges (checked and free) after the query.
//
//     ompl_prmstar_bench --circles DIR SEED MILESTONES QUERIES
// OMPL's circles problem under PathLengthOptimizationObjective
// (ompl_circles_problem.h, DIR the fixtures directory), multi-query: the
// roadmap grown once to MILESTONES, then queries 0 .. QUERIES-1 each on it,
// a fresh ProblemDefinition per query (PRM::setProblemDefinition, which
// clears the query and keeps the roadmap); OMPL keeps each query's start and
// goal milestones in the roadmap (as PRM::solve does). Prints one CSV line
// per query: query,start_x,start_y,goal_x,goal_y,seed,milestones,build_seconds,query_seconds,cost,edges
// (build_seconds the one growRoadmap, the same on every line; query_seconds
// adding that query's goal and start and the A*, whose heuristic under
// length is the Euclidean distance).
//
// Problem, objective and exact collision checks: ompl_thesis_problem.h and
// ompl_circles_problem.h (the same as the RRTstar benchmark's). The roadmap is grown with growRoadmap
// alone, not PRM::solve: solve alternates growing with expandRoadmap's
// random bounce walks (a 2:1 time split) and stops on a wall-clock
// condition, so its milestones are neither PRM*'s uniform ones nor a fixed
// count.

#include "ompl_circles_problem.h"
#include "ompl_thesis_problem.h"

#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/geometric/planners/prm/PRMstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>

namespace og = ompl::geometric;
using namespace thesis;

namespace
{
    // PRMstar with its roadmap growth and its query exposed.
    struct BenchPRMstar : og::PRMstar
    {
        using og::PRMstar::PRMstar;

        void grow(unsigned long n)
        {
            growRoadmap(ob::PlannerTerminationCondition([this, n] { return milestoneCount() >= n; }));
        }

        double query(const ob::State *start, const ob::State *goal)
        {
            goalM_.push_back(addMilestone(si_->cloneState(goal)));
            startM_.push_back(addMilestone(si_->cloneState(start)));
            ob::PathPtr sol;
            maybeConstructSolution(startM_, goalM_, sol);
            return sol ? sol->cost(pdef_->getOptimizationObjective()).value() : std::numeric_limits<double>::infinity();
        }
    };
}  // namespace

int circles_main(const char *dir, unsigned long seed, unsigned long n, std::size_t count)
{
    auto scene = circles::load_scene(dir);
    auto queries = circles::load_queries(dir);
    if (count > queries.size())
    {
        std::fprintf(stderr, "%zu queries asked, %zu in %s\n", count, queries.size(), dir);
        return 2;
    }
    ompl::RNG::setSeed(seed);  // before any sampler or planner exists
    Problem p = circles::make_problem(scene, queries[0]);
    auto planner = std::make_shared<BenchPRMstar>(p.si);
    planner->setProblemDefinition(p.pdef);
    planner->setup();

    auto t0 = std::chrono::steady_clock::now();
    planner->grow(n);
    double build = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    auto objective = p.pdef->getOptimizationObjective();
    for (std::size_t i = 0; i < count; ++i)
    {
        const circles::Query &q = queries[i];
        auto t1 = std::chrono::steady_clock::now();
        planner->setProblemDefinition(peers::make_pdef(p.si, q.start, q.goal, objective));
        ob::ScopedState<ob::RealVectorStateSpace> start(p.si), goal(p.si);
        start[0] = q.start[0];
        start[1] = q.start[1];
        goal[0] = q.goal[0];
        goal[1] = q.goal[1];
        double cost = planner->query(start.get(), goal.get());
        double query = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
        std::printf("%zu,%g,%g,%g,%g,%lu,%lu,%.6f,%.6f,%.9f,%lu\n", i, q.start[0], q.start[1], q.goal[0], q.goal[1],
                    seed, n, build, query, cost, planner->edgeCount());
    }
    return 0;
}

int main(int argc, char **argv)
{
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
    if (argc == 6 && std::strcmp(argv[1], "--circles") == 0)
        return circles_main(argv[2], std::strtoul(argv[3], nullptr, 10), std::strtoul(argv[4], nullptr, 10),
                            std::strtoul(argv[5], nullptr, 10));
    if (argc != 5)
    {
        std::fprintf(stderr, "usage: %s START_X START_Y SEED MILESTONES | --circles DIR SEED MILESTONES QUERIES\n",
                     argv[0]);
        return 2;
    }
    double sx = std::atof(argv[1]), sy = std::atof(argv[2]);
    unsigned long seed = std::strtoul(argv[3], nullptr, 10);
    unsigned long n = std::strtoul(argv[4], nullptr, 10);
    ompl::RNG::setSeed(seed);  // before any sampler or planner exists

    Problem p = make_problem(sx, sy);
    auto planner = std::make_shared<BenchPRMstar>(p.si);
    planner->setProblemDefinition(p.pdef);
    planner->setup();

    auto t0 = std::chrono::steady_clock::now();
    planner->grow(n);
    auto t1 = std::chrono::steady_clock::now();
    ob::ScopedState<ob::RealVectorStateSpace> start(p.si), goal(p.si);
    start[0] = sx;
    start[1] = sy;
    goal[0] = GOAL[0];
    goal[1] = GOAL[1];
    double cost = planner->query(start.get(), goal.get());
    auto t2 = std::chrono::steady_clock::now();
    double build = std::chrono::duration<double>(t1 - t0).count();
    double query = std::chrono::duration<double>(t2 - t1).count();
    std::printf("%g,%g,%lu,%lu,%.6f,%.6f,%.9f,%lu\n", sx, sy, seed, n, build, query, cost, planner->edgeCount());
    return 0;
}
