// torchdoor's inner loop on a MuJoCo world, in C: what MuJoCoWorlds.step runs in Python for
// one world, for n_steps steps of the model's timestep, without returning to Python:
//
//   arm:       ctrl = bias + gain [q; qdot] - guard (numpy's product, then its pairwise sum, as
//              numpy reduces a contiguous row: the same doubles as the Python loop); MuJoCo adds
//              the exact gravity compensation and clips the total at the torque limits;
//   mechanism: the springs' forces -k (q - rest), the latch freed once the handle reaches its
//              threshold (the opening joint's full range) and engaged again once it is back
//              below with the opening below relatch_below (range [lower, max(play, opening)]);
//   readout:   after the steps, each world's state, tool pose and Jacobian in one row of doubles
//              (torchdoor_mj_readout), so that the outer step needs no forward kinematics of
//              its own.
//
// Compiled on first use against the mujoco package's own headers and library
// (torchdoor/backends/mujoco/stepper.py); compile with -ffp-contract=off (no fused multiply-add).
// ctypes releases the GIL during the call, so worlds step in parallel on threads.

#include <math.h>
#include <string.h>

#include "mujoco/mujoco.h"

#define TD_MAX_JOINTS 16

// one world's indices and rules (mirrored by stepper.py's WorldParams, field for field)
typedef struct
{
	int n;                      // arm joints
	int qadr[TD_MAX_JOINTS];    // their qpos addresses
	int vadr[TD_MAX_JOINTS];    // their dof addresses
	int act[TD_MAX_JOINTS];     // their motors
	int guard_on;               // the speed guard acts
	double onset[TD_MAX_JOINTS];  // its onset, rad/s
	double gdamp[TD_MAX_JOINTS];  // its damping, N m s/rad
	int opening_q, opening_v, handle_q, handle_v, opening_jnt;
	int n_springs;
	int spring_q[2], spring_v[2];
	double spring_k[2], spring_rest[2];
	int latch_enabled;
	int latched;                // in and out: the latch's state
	double threshold, relatch_below, play, lower, upper;
	int tool, grip_body, weld;  // the tool body, the grasped body, the grasp's weld
	double grip[3];             // the grip point in the grasped body's frame, m
} TdWorld;

#define TD_MAX_DOFS 64

// numpy's sum of a contiguous row of n doubles (pairwise, 8-way unrolled below 128 values)
static double pairwise_sum(const double* a, int n)
{
	if (n < 8)
	{
		double res = 0.0;
		for (int i = 0; i < n; i++) res += a[i];
		return res;
	}
	double r[8];
	int i;
	for (int j = 0; j < 8; j++) r[j] = a[j];
	for (i = 8; i < n - (n % 8); i += 8)
		for (int j = 0; j < 8; j++) r[j] += a[i + j];
	double res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
	for (; i < n; i++) res += a[i];
	return res;
}

static void set_latch(mjModel* m, TdWorld* w, int latched, double opening)
{
	double upper = w->upper;
	if (latched) upper = w->play > opening ? w->play : opening;
	m->jnt_range[2 * w->opening_jnt] = w->lower;
	m->jnt_range[2 * w->opening_jnt + 1] = upper;
	w->latched = latched;
}

static void mechanism_rules(mjModel* m, mjData* d, TdWorld* w)
{
	for (int s = 0; s < w->n_springs; s++)
		d->qfrc_applied[w->spring_v[s]] = -w->spring_k[s] * (d->qpos[w->spring_q[s]] - w->spring_rest[s]);
	if (!w->latch_enabled) return;
	double handle = d->qpos[w->handle_q], opening = d->qpos[w->opening_q];
	if (w->latched)
	{
		if (handle >= w->threshold) set_latch(m, w, 0, 0.0);
	}
	else if (handle < w->threshold && opening < w->relatch_below)
		set_latch(m, w, 1, opening);
}

// n_steps steps of one world under the affine law (bias (n,), gain (n, 2n) row-major); 0, or
// -1 for a malformed world
static int steps_one(mjModel* m, mjData* d, TdWorld* w, const double* bias, const double* gain,
					 int n_steps)
{
	const int n = w->n;
	if (n < 1 || n > TD_MAX_JOINTS) return -1;
	double x[2 * TD_MAX_JOINTS], prod[2 * TD_MAX_JOINTS];
	for (int step = 0; step < n_steps; step++)
	{
		for (int j = 0; j < n; j++)
		{
			x[j] = d->qpos[w->qadr[j]];
			x[n + j] = d->qvel[w->vadr[j]];
		}
		int past = 0;
		if (w->guard_on)
			for (int j = 0; j < n; j++)
				if (fabs(x[n + j]) - w->onset[j] > 0) past = 1;
		for (int i = 0; i < n; i++)
		{
			const double* g = gain + 2 * n * i;
			for (int j = 0; j < 2 * n; j++) prod[j] = g[j] * x[j];
			double tau = bias[i] + pairwise_sum(prod, 2 * n);
			if (past)
			{
				double qd = x[n + i], excess = fabs(qd) - w->onset[i];
				double sign = (qd > 0) - (qd < 0);
				tau = tau - w->gdamp[i] * sign * (excess > 0 ? excess : 0.0);
			}
			d->ctrl[w->act[i]] = tau;
		}
		mechanism_rules(m, d, w);
		mj_step(m, d);
	}
	return 0;
}

// the size of one world's readout row for n arm joints (stepper.py's readout_layout)
static int readout_size(int n) { return 2 * n + 3 + 4 + 6 * n + 3 + 6 + 2; }

// one world's state now, in the row out (readout_size(n) doubles): q (n) rad, qdot (n) rad/s,
// the tool body's origin (3) m and orientation (4, wxyz), the geometric Jacobian there (6 x n,
// rows linear then angular, the arm's columns), the grip point (3) m, the weld's wrench on the
// grasped body (6) N, N m (zeros unless it has its 6 rows), the opening and the handle. Runs
// mj_kinematics and mj_comPos first, so poses and Jacobian are those of the current qpos
// (after mj_step, MuJoCo's poses are those before its last integration). 0, or -1.
int torchdoor_mj_readout(const mjModel* m, mjData* d, const TdWorld* w, double* out)
{
	const int n = w->n, nv = m->nv;
	if (n < 1 || n > TD_MAX_JOINTS || nv > TD_MAX_DOFS) return -1;
	mj_kinematics(m, d);
	mj_comPos(m, d);
	double jacp[3 * TD_MAX_DOFS], jacr[3 * TD_MAX_DOFS];
	mj_jacBody(m, d, jacp, jacr, w->tool);
	double* o = out;
	for (int j = 0; j < n; j++) *o++ = d->qpos[w->qadr[j]];
	for (int j = 0; j < n; j++) *o++ = d->qvel[w->vadr[j]];
	for (int k = 0; k < 3; k++) *o++ = d->xpos[3 * w->tool + k];
	for (int k = 0; k < 4; k++) *o++ = d->xquat[4 * w->tool + k];
	for (int r = 0; r < 3; r++)
		for (int j = 0; j < n; j++) *o++ = jacp[r * nv + w->vadr[j]];
	for (int r = 0; r < 3; r++)
		for (int j = 0; j < n; j++) *o++ = jacr[r * nv + w->vadr[j]];
	double rotated[3];
	mju_mulMatVec3(rotated, d->xmat + 9 * w->grip_body, w->grip);
	for (int k = 0; k < 3; k++) *o++ = d->xpos[3 * w->grip_body + k] + rotated[k];
	int rows[6], count = 0;
	for (int i = 0; i < d->nefc; i++)
		if (d->efc_type[i] == mjCNSTR_EQUALITY && d->efc_id[i] == w->weld)
		{
			if (count < 6) rows[count] = i;
			count++;
		}
	for (int k = 0; k < 6; k++) *o++ = count == 6 ? -d->efc_force[rows[k]] : 0.0;
	*o++ = d->qpos[w->opening_q];
	*o++ = d->qpos[w->handle_q];
	return 0;
}

// n_steps steps of the worlds rows[0..count) of the arrays ms, ds, ws, under the affine laws
// bias (count, n) and gain (count, n, 2n) (row i for world rows[i]), the speed guard's onset and
// damping (n,) each (NULL: no guard); then each world's readout into row rows[i] of out
// (readout_size(n) doubles a row). 0, or -1 - i for a malformed world rows[i].
int torchdoor_mj_step_worlds(mjModel** ms, mjData** ds, TdWorld* ws, const int* rows, int count,
							 const double* bias, const double* gain, const double* onset,
							 const double* gdamp, int n_steps, double* out)
{
	for (int i = 0; i < count; i++)
	{
		const int k = rows[i];
		TdWorld* w = ws + k;
		const int n = w->n;
		if (n < 1 || n > TD_MAX_JOINTS) return -1 - i;
		w->guard_on = onset != NULL;
		if (onset != NULL)
			for (int j = 0; j < n; j++)
			{
				w->onset[j] = onset[j];
				w->gdamp[j] = gdamp[j];
			}
		if (steps_one(ms[k], ds[k], w, bias + n * i, gain + 2 * n * n * i, n_steps) != 0)
			return -1 - i;
		if (torchdoor_mj_readout(ms[k], ds[k], w, out + readout_size(n) * k) != 0) return -1 - i;
	}
	return 0;
}

// the size of TdWorld, for the test that Python's mirror agrees
int torchdoor_mj_world_size(void) { return (int)sizeof(TdWorld); }

// readout_size for n arm joints, for the test that stepper.py's layout agrees
int torchdoor_mj_readout_size(int n) { return readout_size(n); }
