// What every OMPL peer problem shares (ompl_thesis_problem.h,
// ompl_circles_problem.h): a 2-D box with disk obstacles, its exact
// validity checks (as hapf's Workspace::is_free / segment_is_free: segment-
// disk distance, endpoints strictly inside the box, which is convex; no
// discretisation), the state space, motion validator and problem definition
// with a GoalState, and the objective the caller chooses.
#pragma once

#include <ompl/base/MotionValidator.h>
#include <ompl/base/OptimizationObjective.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/goals/GoalState.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <utility>
#include <vector>

namespace ob = ompl::base;

namespace peers
{
    struct Disk
    {
        double x, y, r;
    };

    /// The open box (lo, hi) minus the closed disks.
    struct Scene
    {
        double lo[2], hi[2];
        std::vector<Disk> disks;

        bool in_box(const double *p) const
        {
            return p[0] > lo[0] && p[0] < hi[0] && p[1] > lo[1] && p[1] < hi[1];
        }

        static double point_segment_distance(double px, double py, const double *a, const double *b)
        {
            double dx = b[0] - a[0], dy = b[1] - a[1];
            double l2 = dx * dx + dy * dy;
            if (l2 == 0.0)
                return std::hypot(px - a[0], py - a[1]);
            double t = ((px - a[0]) * dx + (py - a[1]) * dy) / l2;
            t = std::min(1.0, std::max(0.0, t));
            return std::hypot(px - (a[0] + t * dx), py - (a[1] + t * dy));
        }

        bool segment_free(const double *a, const double *b) const
        {
            if (!in_box(a) || !in_box(b))  // the box is convex
                return false;
            for (const Disk &d : disks)
                if (point_segment_distance(d.x, d.y, a, b) <= d.r)
                    return false;
            return true;
        }

        bool point_free(const double *p) const
        {
            return segment_free(p, p);
        }
    };

    inline const double *xy(const ob::State *s)
    {
        return s->as<ob::RealVectorStateSpace::StateType>()->values;
    }

    class ExactMotionValidator : public ob::MotionValidator
    {
    public:
        ExactMotionValidator(const ob::SpaceInformationPtr &si, std::shared_ptr<const Scene> scene)
          : ob::MotionValidator(si), scene_(std::move(scene))
        {
        }
        bool checkMotion(const ob::State *s1, const ob::State *s2) const override
        {
            if (track_)
                longest_ = std::max(longest_, si_->distance(s1, s2));
            bool ok = scene_->segment_free(xy(s1), xy(s2));
            if (ok)
                ++valid_;
            else
                ++invalid_;
            return ok;
        }
        bool checkMotion(const ob::State *s1, const ob::State *s2,
                         std::pair<ob::State *, double> &lastValid) const override
        {
            // Not used by RRTstar or PRMstar; report no progress on failure.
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

    private:
        std::shared_ptr<const Scene> scene_;
    };

    struct Problem
    {
        ob::SpaceInformationPtr si;
        ob::ProblemDefinitionPtr pdef;
    };

    using ObjectiveFactory = std::function<ob::OptimizationObjectivePtr(const ob::SpaceInformationPtr &)>;

    /// The space information of a scene: the box as the bounds, the exact
    /// checks (the problem's pdef is left empty).
    inline ob::SpaceInformationPtr make_space(std::shared_ptr<const Scene> scene)
    {
        auto space = std::make_shared<ob::RealVectorStateSpace>(2);
        ob::RealVectorBounds bounds(2);
        for (int i = 0; i < 2; ++i)
        {
            bounds.setLow(i, scene->lo[i]);
            bounds.setHigh(i, scene->hi[i]);
        }
        space->setBounds(bounds);
        auto si = std::make_shared<ob::SpaceInformation>(space);
        si->setStateValidityChecker([scene](const ob::State *s) { return scene->point_free(xy(s)); });
        si->setMotionValidator(std::make_shared<ExactMotionValidator>(si, scene));
        si->setup();
        return si;
    }

    /// One query's problem definition on `si`: the start, the goal as a
    /// GoalState (threshold 1e-9), the objective.
    inline ob::ProblemDefinitionPtr make_pdef(const ob::SpaceInformationPtr &si, const double start[2],
                                              const double goal[2], const ob::OptimizationObjectivePtr &objective)
    {
        ob::ScopedState<ob::RealVectorStateSpace> s(si), g(si);
        s[0] = start[0];
        s[1] = start[1];
        g[0] = goal[0];
        g[1] = goal[1];
        auto pdef = std::make_shared<ob::ProblemDefinition>(si);
        pdef->addStartState(s);
        auto gs = std::make_shared<ob::GoalState>(si);
        gs->setState(g);
        gs->setThreshold(1e-9);
        pdef->setGoal(gs);
        pdef->setOptimizationObjective(objective);
        return pdef;
    }

    inline Problem make_problem(std::shared_ptr<const Scene> scene, const double start[2], const double goal[2],
                                const ObjectiveFactory &objective)
    {
        auto si = make_space(std::move(scene));
        return {si, make_pdef(si, start, goal, objective(si))};
    }

}  // namespace peers
