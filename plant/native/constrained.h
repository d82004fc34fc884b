/* C twin of plant/constrained.py: accelerations and brake reactions of the arm with any of
 * its passive joints locked, and the speeds after ideal brakes lock moving joints. Same
 * operations in the same order as the Python (bit-identical results). */
#ifndef PA_CONSTRAINED_H
#define PA_CONSTRAINED_H

/* M q'' + c = tau + R2 e2 + R3 e3 with r = tau - c (plant.constrained): writes
 * (qdd1, qdd2, qdd3, reaction2, reaction3) into out[5]; a locked joint's acceleration is
 * exactly 0, an unlocked joint's reaction 0. */
void constrained_accelerations(double m11, double m12, double m13, double m22, double m23,
                               double m33, double r1, double r2, double r3, int locked2,
                               int locked3, double out[5]);

/* Speeds just after the plastic impulse of ideal brakes locking joints 2 and/or 3 (the
 * unlocked joints' generalized momenta are conserved): (qd1, qd2, qd3) into out[3]. */
void constrained_locking_velocities(double m11, double m12, double m13, double m22,
                                    double m23, double m33, double qd1, double qd2,
                                    double qd3, int locked2, int locked3, double out[3]);

#endif
