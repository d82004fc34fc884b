/* C twin of controller/supervisor.py. */
#include "supervisor.h"

#include <math.h>

void brake_commands(int controlled_joint, double *brake2, double *brake3)
{
    /* BRAKES_FOR_JOINT: link 3 locks joint 2, link 2 locks joint 3, link 1 both. */
    *brake2 = controlled_joint == 2 ? 0.0 : 1.0;
    *brake3 = controlled_joint == 3 ? 0.0 : 1.0;
}

void supervisor_init(PointToPointSupervisor *s, const double targets[3])
{
    int i;
    for (i = 0; i < 3; ++i) {
        s->targets[i] = targets[i];
        s->order[i] = 3 - i;
    }
    s->move_duration = 3.0;
    s->position_tolerance = 0.01;
    s->velocity_tolerance = 0.02;
    s->dwell_time = 0.2;
    s->phase = 0;
    s->has_move = 0;
    s->move.start = s->move.target = s->move.start_time = 0.0;
    s->move.duration = s->move_duration;
    s->settled_for = 0.0;
    s->done = 0;
}

int supervisor_controlled_joint(const PointToPointSupervisor *s)
{
    return s->order[s->phase];
}

static void start_move(PointToPointSupervisor *s, double t, const double q[3])
{
    const int joint = s->order[s->phase];
    s->move.start = q[joint - 1];
    s->move.target = s->targets[joint - 1];
    s->move.start_time = t;
    s->move.duration = s->move_duration;
    s->has_move = 1;
    s->settled_for = 0.0;
}

int supervisor_update(PointToPointSupervisor *s, double t, double dt, const double q[3],
                      const double qd[3], double r[3], int *switched)
{
    *switched = 0;
    if (!s->has_move) {
        start_move(s, t, q);
    } else {
        const int i = s->order[s->phase] - 1;
        const int inside = (t >= quintic_reference_end_time(&s->move)
                            && fabs(q[i] - s->targets[i]) <= s->position_tolerance
                            && fabs(qd[i]) <= s->velocity_tolerance);
        s->settled_for = inside ? s->settled_for + dt : 0.0;
        if (s->settled_for >= s->dwell_time) {
            if (s->phase + 1 < 3) {
                s->phase += 1;
                start_move(s, t, q);
                *switched = 1;
            } else {
                s->done = 1;
            }
        }
    }
    quintic_reference_evaluate(&s->move, t, r);
    return s->order[s->phase];
}
