/* The nonlinear plant's right-hand side (physics.c): a C port of hydroservo.sim.servo, the
 * parameter array's fields in hydroservo.model.physics.PHYSICS_FIELDS order. */
#ifndef HYDROSERVO_PHYSICS_H
#define HYDROSERVO_PHYSICS_H

#define PHYSICS_TRAVEL 3

void physics_rhs(const double *z, const long *idx, const double *par, long n_par, int nz,
                 double *out);
double physics_rate(const double *z, const long *idx, const double *par);
long physics_substeps(const double *z, const long *idx, const double *par, double h,
                      double rate_step);
int physics_violation(const double *z, const long *idx, const double *par);
int physics_state(const double *z, const long *idx, const double *par, int nz, double *out);

#endif
