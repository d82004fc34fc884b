/* C twin of controller/supervisor.py: brake commands per controlled joint and the
 * point-to-point supervisor (joints positioned one after the other, joint 1 last). */
#ifndef PA_SUPERVISOR_H
#define PA_SUPERVISOR_H

#include "reference.h"

/* (brake2_cmd, brake3_cmd) for controlled joint 1, 2 or 3 (1 engaged, 0 released). */
void brake_commands(int controlled_joint, double *brake2, double *brake3);

typedef struct {
    /* configuration */
    double targets[3];
    int order[3];
    double move_duration, position_tolerance, velocity_tolerance, dwell_time;
    /* state (PointToPointSupervisor.get_state) */
    int phase;
    int has_move;                /* move is not None */
    QuinticReference move;
    double settled_for;
    int done;
} PointToPointSupervisor;

/* The defaults of the Python constructor: order (3, 2, 1), 3 s moves, 0.01 rad and
 * 0.02 rad/s bands, 0.2 s dwell. */
void supervisor_init(PointToPointSupervisor *s, const double targets[3]);
int supervisor_controlled_joint(const PointToPointSupervisor *s);
/* One sample: the controlled joint, its reference r[3] and whether a phase started
 * (PointToPointSupervisor.update). */
int supervisor_update(PointToPointSupervisor *s, double t, double dt, const double q[3],
                      const double qd[3], double r[3], int *switched);

#endif
