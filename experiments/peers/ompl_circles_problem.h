// OMPL's 2-D circles problem under path length as an OMPL problem, the
// peer of hapf's `[cost] objective = ["length"]` on
// experiments/workspaces/ompl_circles.toml (issue 30).
//
// Scene: the 70 disks of tests/fixtures/ompl_circles/circle_obstacles.txt
// (`id x y r` after two header lines), the bounds their bounding box grown
// by MARGIN = 1 m, as `coordinator import ompl-circles` writes the
// workspace ([1, 67] x [-5.6, 63]); exact checks (ompl_problem.h).
// Queries: circle_queries.txt (`i start: x y`, `i goal: x y`), query i is
// the i-th start/goal pair, as the import numbers them.
// Objective: ompl::base::PathLengthOptimizationObjective (motion cost the
// Euclidean distance, its cost threshold set to -inf so that no planner
// stops early on it).
#pragma once

#include "ompl_problem.h"

#include <ompl/base/objectives/PathLengthOptimizationObjective.h>

#include <array>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace circles
{
    using peers::ExactMotionValidator;
    using peers::Problem;
    using peers::xy;

    const double MARGIN = 1.0;

    struct Query
    {
        double start[2], goal[2];
    };

    inline std::shared_ptr<const peers::Scene> load_scene(const std::string &dir)
    {
        std::ifstream in(dir + "/circle_obstacles.txt");
        if (!in)
            throw std::runtime_error("cannot read " + dir + "/circle_obstacles.txt");
        std::string line;
        std::getline(in, line);  // units: meter
        std::getline(in, line);  // x y r
        auto s = std::make_shared<peers::Scene>();
        double inf = std::numeric_limits<double>::infinity();
        s->lo[0] = s->lo[1] = inf;
        s->hi[0] = s->hi[1] = -inf;
        int id;
        peers::Disk d;
        while (in >> id >> d.x >> d.y >> d.r)
        {
            s->disks.push_back(d);
            s->lo[0] = std::min(s->lo[0], d.x - d.r);
            s->lo[1] = std::min(s->lo[1], d.y - d.r);
            s->hi[0] = std::max(s->hi[0], d.x + d.r);
            s->hi[1] = std::max(s->hi[1], d.y + d.r);
        }
        if (s->disks.empty())
            throw std::runtime_error("no disks in " + dir + "/circle_obstacles.txt");
        for (int i = 0; i < 2; ++i)
        {
            s->lo[i] -= MARGIN;
            s->hi[i] += MARGIN;
        }
        return s;
    }

    inline std::vector<Query> load_queries(const std::string &dir)
    {
        std::ifstream in(dir + "/circle_queries.txt");
        if (!in)
            throw std::runtime_error("cannot read " + dir + "/circle_queries.txt");
        std::vector<Query> out;
        std::string line;
        bool have_start = false;
        Query q{};
        while (std::getline(in, line))
        {
            std::istringstream ls(line);
            int i;
            std::string kind;
            double x, y;
            if (!(ls >> i >> kind >> x >> y))
                continue;
            if (kind == "start:")
            {
                q.start[0] = x;
                q.start[1] = y;
                have_start = true;
            }
            else if (kind == "goal:" && have_start)
            {
                q.goal[0] = x;
                q.goal[1] = y;
                out.push_back(q);
                have_start = false;
            }
        }
        return out;
    }

    inline ob::OptimizationObjectivePtr length_objective(const ob::SpaceInformationPtr &si)
    {
        auto obj = std::make_shared<ob::PathLengthOptimizationObjective>(si);
        obj->setCostThreshold(ob::Cost(-std::numeric_limits<double>::infinity()));  // never "satisfied"
        return obj;
    }

    inline Problem make_problem(const std::shared_ptr<const peers::Scene> &scene, const Query &q)
    {
        return peers::make_problem(scene, q.start, q.goal, length_objective);
    }

}  // namespace circles
