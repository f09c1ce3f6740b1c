// torchdoor's inner loop (1)-(2) inside PyBullet: a physics-server plugin whose pre-tick callback
// runs, before every simulation step of its client, what torchdoor.backends.pybullet.world.step_worlds and
// torchdoor.backends.pybullet.mechanism.Mechanism.pre_step do in Python:
//
//   arm:       tau = clip(bias + gain [q; qdot] + g(q) - guard, -limit, limit), set as torques,
//              g(q) PyBullet's inverse dynamics at zero velocity and acceleration, the guard
//              damping the speed above each joint's onset;
//   mechanism: the springs' torques -k (q - rest), the latch freed once the handle reaches its
//              threshold and engaged again once it is back below with the opening below
//              relatch_below (joint limits switched at run time).
//
// Python sets the affine law (bias, gain), the guard and the torque limits once per outer step
// and then only calls stepSimulation. The arithmetic is numpy's, in numpy's order (the products
// summed pairwise, 8-way unrolled, as numpy's reduction of a contiguous row does), so a roll-out
// is the same bit for bit on either path; compile with -ffp-contract=off (no fused multiply-add).
//
// The law and the state travel through a mailbox: a numpy array of doubles that Python owns and
// hands over once (BOX; the physics server runs in Python's process, DIRECT or GUI). Its layout
// is BOX_LAYOUT below, and the commands are enum Command: the same names as Python's
// torchdoor/backends/pybullet/layout.py (MAILBOX, READ, Command), which a test compares with
// torchdoor_field() and torchdoor_command() of the compiled plugin. For an arm of n joints:
//   [0, n)              bias           (Python writes; LAW copies it)
//   [n, n + 2n^2)       gain (n, 2n), row-major
//   P = n + 2n^2:
//   [P, P + 2n)         q, qdot read at the start of the latest tick the law acted in
//   R = P + 2n (READ writes):
//   R + 0, 1            the mechanism's opening and handle joint positions
//   R + 2 .. 4          the tool link's frame origin (forward kinematics), world frame
//   R + 5 .. 11         the grip link's frame origin and quaternion (xyzw)
//   R + 12 ..           q (n), qdot (n) now
//   then                the grasp constraint's reaction forces (6), the latch state (1)
// (BOX_DOUBLES(n) in all). Every value is the one PyBullet's own calls would return
// (getJointStates, getLinkState(computeForwardKinematics=True), getConstraintState).
//
// Commands, all in the integer arguments: PyBullet passes a plugin's float arguments as float32,
// so every double travels as the two int32 halves of its bits (D(...) below: 2 ints each).
//   1 ARM        [1, body, n, joint indices (n)]
//   2 MECHANISM  [2, body, opening joint, handle joint, n springs, spring joints...,
//                 latch enabled, D(k...), D(rest...), D(threshold, relatch_below, play,
//                 opening lower, opening upper)]
//   3 LAW        [3, steps]: the law in the mailbox acts for the next ``steps`` ticks only (a
//                stepSimulation Python makes beyond them, say to flush a command, steps the
//                bare world as the Python path does)
//   4 LATCH      [4, latched, enabled]: the state Python's reset left the latch in
//   5 QUERY      returns 1 if latched, 0 if not (the mechanism's latch state for Python)
//   6 OFF        the inner loop stops acting (the arm's torques are Python's again)
//   7 LIMITS     [7, guard on, D(onset (n), guard damping (n), torque limit (n))]
//   8 BOX        [8, address low, address high, doubles]: the mailbox (after ARM; 0, 0 drops it)
//   9 READ       [9, tool link, grip link, grasp constraint or -1]: the state after a step into
//                the mailbox (a mechanism must be set)
// Every command returns 0 on success (5: the state), -1 on a malformed one.

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "PhysicsClientC_API.h"
#include "SharedMemoryPublic.h"
#include "plugins/b3PluginContext.h"

#define MAX_JOINTS 16

enum Command
{
	CMD_ARM = 1,
	CMD_MECHANISM = 2,
	CMD_LAW = 3,
	CMD_LATCH = 4,
	CMD_QUERY = 5,
	CMD_OFF = 6,
	CMD_LIMITS = 7,
	CMD_BOX = 8,
	CMD_READ = 9,
};
static const char* const COMMAND_NAMES[] = {
	"", "ARM", "MECHANISM", "LAW", "LATCH", "QUERY", "OFF", "LIMITS", "BOX", "READ"};

// the mailbox, field by field: a + b n + c n^2 doubles each, in this order (READ writes from
// "opening" on)
struct Field
{
	const char* name;
	int a, b, c;
};
static const struct Field BOX_LAYOUT[] = {
	{"bias", 0, 1, 0},
	{"gain", 0, 0, 2},
	{"pre_q", 0, 1, 0},
	{"pre_qd", 0, 1, 0},
	{"opening", 1, 0, 0},
	{"handle", 1, 0, 0},
	{"tool", 3, 0, 0},
	{"grip_origin", 3, 0, 0},
	{"grip_quat", 4, 0, 0},
	{"q", 0, 1, 0},
	{"qd", 0, 1, 0},
	{"reaction", 6, 0, 0},
	{"latched", 1, 0, 0},
};
#define N_FIELDS ((int)(sizeof(BOX_LAYOUT) / sizeof(BOX_LAYOUT[0])))

// where field `name` starts in the mailbox of an n-joint arm (its size in *size); -1 if none
static int field_offset(const char* name, int n, int* size)
{
	int at = 0;
	for (int i = 0; i < N_FIELDS; i++)
	{
		const struct Field* f = &BOX_LAYOUT[i];
		int len = f->a + f->b * n + f->c * n * n;
		if (!strcmp(f->name, name))
		{
			if (size) *size = len;
			return at;
		}
		at += len;
	}
	return -1;
}

static int box_doubles(int n)
{
	int size = 0;
	return field_offset("latched", n, &size) + size;
}
#define BOX_DOUBLES(n) box_doubles(n)

struct Arm
{
	int body;
	int n;
	int joints[MAX_JOINTS];
	int u_index[MAX_JOINTS];
	double bias[MAX_JOINTS];
	double gain[MAX_JOINTS][2 * MAX_JOINTS];
	double onset[MAX_JOINTS];
	double guard[MAX_JOINTS];
	double limit[MAX_JOINTS];
	int guard_on;
	int has_law;
};

struct Latch
{
	int body;
	int opening, handle;
	int u_index[2];
	int n_springs;
	int spring_joint[2];
	double k[2], rest[2];
	double threshold, relatch_below, play, lower, upper;
	int enabled, latched;
};

struct State
{
	int active;
	int remaining;  // ticks the current law still acts for
	double* box;    // the mailbox (Python's array), or 0
	struct Arm arm;
	int has_latch;
	struct Latch latch;
};

// a double sent as the two int32 halves of its bits
static double D(const int* p)
{
	double d;
	memcpy(&d, p, sizeof(double));
	return d;
}

// numpy's sum of a contiguous row of n doubles (its pairwise_sum for n <= 128)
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

// the plugin's own client caches no body until it syncs: its joint lookups (b3GetJointInfo,
// b3GetJointState) need the cache, so every set-up command syncs first
static void sync_bodies(b3PhysicsClientHandle c)
{
	b3SubmitClientCommandAndWaitStatus(c, b3InitSyncBodyInfoCommand(c));
}

extern "C"
{
	// one row of the law: bias + gain . [q; qdot] (numpy's product, then its pairwise sum) + g,
	// x = [q; qdot] (2n values); exported for the tests, which compare it with numpy
	B3_SHARED_API double torchdoor_law_row(double bias, const double* gain, const double* x, int n,
										   double g)
	{
		double prod[2 * MAX_JOINTS];
		for (int j = 0; j < 2 * n; j++) prod[j] = gain[j] * x[j];
		return bias + pairwise_sum(prod, 2 * n) + g;
	}
}

static int u_index_of(b3PhysicsClientHandle c, int body, int joint)
{
	struct b3JointInfo info;
	if (!b3GetJointInfo(c, body, joint, &info)) return -1;
	return info.m_uIndex;
}

// whether the state of every listed joint of ``body`` can be read (the cache knows them)
static int readable(b3PhysicsClientHandle c, int body, const int* joints, int n)
{
	b3SharedMemoryStatusHandle st =
		b3SubmitClientCommandAndWaitStatus(c, b3RequestActualStateCommandInit(c, body));
	if (b3GetStatusType(st) != CMD_ACTUAL_STATE_UPDATE_COMPLETED) return 0;
	for (int j = 0; j < n; j++)
	{
		struct b3JointSensorState s;
		if (!b3GetJointState(c, st, joints[j], &s)) return 0;
	}
	return 1;
}

static void set_limits(b3PhysicsClientHandle c, const struct Latch* l, double lower, double upper)
{
	b3SharedMemoryCommandHandle cmd = b3InitChangeDynamicsInfo(c);
	b3ChangeDynamicsInfoSetJointLimit(cmd, l->body, l->opening, lower, upper);
	b3SubmitClientCommandAndWaitStatus(c, cmd);
}

static void arm_step(b3PhysicsClientHandle c, struct Arm* a, double* box)
{
	const int n = a->n;
	double x[3 * MAX_JOINTS];  // [q; qdot; g(q)], as Python's row
	b3SharedMemoryStatusHandle st =
		b3SubmitClientCommandAndWaitStatus(c, b3RequestActualStateCommandInit(c, a->body));
	for (int j = 0; j < n; j++)
	{
		struct b3JointSensorState s;
		b3GetJointState(c, st, a->joints[j], &s);
		x[j] = s.m_jointPosition;
		x[n + j] = s.m_jointVelocity;
	}
	if (box) memcpy(box + field_offset("pre_q", n, 0), x, 2 * n * sizeof(double));  // pre_q, pre_qd
	double zeros[MAX_JOINTS] = {0};
	b3SharedMemoryCommandHandle id =
		b3CalculateInverseDynamicsCommandInit2(c, a->body, x, n, zeros, zeros, n);
	b3CalculateInverseDynamicsSetFlags(id, 0);
	st = b3SubmitClientCommandAndWaitStatus(c, id);
	int dofs = 0;
	b3GetStatusInverseDynamicsJointForces(st, 0, &dofs, 0);
	if (dofs == n) b3GetStatusInverseDynamicsJointForces(st, 0, 0, x + 2 * n);
	double tau[MAX_JOINTS];
	int past = 0;
	for (int i = 0; i < n; i++)
	{
		tau[i] = torchdoor_law_row(a->bias[i], a->gain[i], x, n, x[2 * n + i]);
		if (a->guard_on && fabs(x[n + i]) - a->onset[i] > 0) past = 1;
	}
	if (past)  // numpy: tau - damping * sign(qd) * maximum(excess, 0), where any joint is past
	{
		for (int i = 0; i < n; i++)
		{
			double qd = x[n + i];
			double excess = fabs(qd) - a->onset[i];
			double sign = qd > 0 ? 1.0 : (qd < 0 ? -1.0 : (qd == 0 ? 0.0 : qd));  // np.sign
			double over = (isnan(excess) || excess > 0.0) ? excess : 0.0;  // np.maximum
			tau[i] = tau[i] - a->guard[i] * sign * over;
		}
	}
	b3SharedMemoryCommandHandle cmd = b3JointControlCommandInit2(c, a->body, CONTROL_MODE_TORQUE);
	for (int i = 0; i < n; i++)
	{
		// numpy's maximum, then minimum (both keep a NaN)
		double t = (isnan(tau[i]) || tau[i] > -a->limit[i]) ? tau[i] : -a->limit[i];
		t = (isnan(t) || t < a->limit[i]) ? t : a->limit[i];
		b3JointControlSetDesiredForceTorque(cmd, a->u_index[i], t);
	}
	b3SubmitClientCommandAndWaitStatus(c, cmd);
}

static void latch_step(b3PhysicsClientHandle c, struct Latch* l)
{
	b3SharedMemoryStatusHandle st =
		b3SubmitClientCommandAndWaitStatus(c, b3RequestActualStateCommandInit(c, l->body));
	double pos[2];
	for (int j = 0; j < 2; j++)
	{
		struct b3JointSensorState s;
		b3GetJointState(c, st, j, &s);
		pos[j] = s.m_jointPosition;
	}
	for (int s = 0; s < l->n_springs; s++)
	{
		int j = l->spring_joint[s];
		b3SharedMemoryCommandHandle cmd =
			b3JointControlCommandInit2(c, l->body, CONTROL_MODE_TORQUE);
		b3JointControlSetDesiredForceTorque(cmd, l->u_index[j], -l->k[s] * (pos[j] - l->rest[s]));
		b3SubmitClientCommandAndWaitStatus(c, cmd);
	}
	if (!l->enabled) return;
	double handle = pos[l->handle], opening = pos[l->opening];
	if (l->latched)
	{
		if (handle >= l->threshold)
		{
			set_limits(c, l, l->lower, l->upper);
			l->latched = 0;
		}
	}
	else if (handle < l->threshold && opening < l->relatch_below)
	{
		set_limits(c, l, l->lower, opening > l->play ? opening : l->play);  // Python's max
		l->latched = 1;
	}
}

// a link's URDF frame (world), as getLinkState(body, link, computeForwardKinematics=True)
static int link_frame(b3PhysicsClientHandle c, int body, int link, double* pos, double* orn)
{
	b3SharedMemoryCommandHandle cmd = b3RequestActualStateCommandInit(c, body);
	b3RequestActualStateCommandComputeForwardKinematics(cmd, 1);
	b3SharedMemoryStatusHandle st = b3SubmitClientCommandAndWaitStatus(c, cmd);
	struct b3LinkState ls;
	if (b3GetStatusType(st) != CMD_ACTUAL_STATE_UPDATE_COMPLETED || !b3GetLinkState(c, st, link, &ls))
		return -1;
	memcpy(pos, ls.m_worldLinkFramePosition, 3 * sizeof(double));
	if (orn) memcpy(orn, ls.m_worldLinkFrameOrientation, 4 * sizeof(double));
	return 0;
}

// READ: the state after a step, in the order Python reads it (mechanism joints, tool, grip,
// arm joints, grasp reaction)
static int read_state(b3PhysicsClientHandle c, struct State* s, int tool_link, int grip_link,
					  int constraint)
{
	const int n = s->arm.n;
	double* box = s->box;
	// the READ fields of BOX_LAYOUT, by name
	double* q = box + field_offset("q", n, 0);
	double* qd = box + field_offset("qd", n, 0);
	double* f = box + field_offset("reaction", n, 0);
	b3SharedMemoryStatusHandle st =
		b3SubmitClientCommandAndWaitStatus(c, b3RequestActualStateCommandInit(c, s->latch.body));
	struct b3JointSensorState js;
	if (!b3GetJointState(c, st, s->latch.opening, &js)) return -1;
	box[field_offset("opening", n, 0)] = js.m_jointPosition;
	if (!b3GetJointState(c, st, s->latch.handle, &js)) return -1;
	box[field_offset("handle", n, 0)] = js.m_jointPosition;
	if (link_frame(c, s->arm.body, tool_link, box + field_offset("tool", n, 0), 0) < 0) return -1;
	if (link_frame(c, s->latch.body, grip_link, box + field_offset("grip_origin", n, 0),
				   box + field_offset("grip_quat", n, 0)) < 0)
		return -1;
	st = b3SubmitClientCommandAndWaitStatus(c, b3RequestActualStateCommandInit(c, s->arm.body));
	for (int j = 0; j < n; j++)
	{
		if (!b3GetJointState(c, st, s->arm.joints[j], &js)) return -1;
		q[j] = js.m_jointPosition;
		qd[j] = js.m_jointVelocity;
	}
	memset(f, 0, 6 * sizeof(double));
	if (constraint >= 0)
	{
		st = b3SubmitClientCommandAndWaitStatus(c, b3InitGetUserConstraintStateCommand(c, constraint));
		struct b3UserConstraintState cs;
		if (!b3GetStatusUserConstraintState(st, &cs)) return -1;
		for (int k = 0; k < cs.m_numDofs && k < 6; k++) f[k] = cs.m_appliedConstraintForces[k];
	}
	box[field_offset("latched", n, 0)] = s->latch.latched;
	return 0;
}

extern "C"
{
	// the layout by name, for the test that Python's table agrees: a field's offset in the
	// mailbox of an n-joint arm (its size in *size), -1 if there is none
	B3_SHARED_API int torchdoor_field(const char* name, int n, int* size)
	{
		return field_offset(name, n, size);
	}

	// a command's number by its name, -1 if there is none
	B3_SHARED_API int torchdoor_command(const char* name)
	{
		for (int i = 1; i < (int)(sizeof(COMMAND_NAMES) / sizeof(COMMAND_NAMES[0])); i++)
			if (!strcmp(COMMAND_NAMES[i], name)) return i;
		return -1;
	}

	B3_SHARED_API int initPlugin_torchdoor_step(struct b3PluginContext* context)
	{
		struct State* s = new State;
		memset(s, 0, sizeof(State));
		context->m_userPointer = s;
		return SHARED_MEMORY_MAGIC_NUMBER;
	}

	B3_SHARED_API void exitPlugin_torchdoor_step(struct b3PluginContext* context)
	{
		delete (struct State*)context->m_userPointer;
		context->m_userPointer = 0;
	}

	B3_SHARED_API int preTickPluginCallback_torchdoor_step(struct b3PluginContext* context)
	{
		struct State* s = (struct State*)context->m_userPointer;
		if (!s || !s->active || !s->arm.has_law || s->remaining <= 0) return 0;
		s->remaining--;
		// the order of Python's step: the arm's torques, then the mechanism's springs and latch
		arm_step(context->m_physClient, &s->arm, s->box);
		if (s->has_latch) latch_step(context->m_physClient, &s->latch);
		return 0;
	}

	B3_SHARED_API int executePluginCommand_torchdoor_step(struct b3PluginContext* context,
														  const struct b3PluginArguments* args)
	{
		struct State* s = (struct State*)context->m_userPointer;
		b3PhysicsClientHandle c = context->m_physClient;
		if (!s || args->m_numInts < 1) return -1;
		switch (args->m_ints[0])
		{
			case CMD_ARM:
			{
				int n = args->m_numInts >= 3 ? args->m_ints[2] : -1;
				if (n < 1 || n > MAX_JOINTS || args->m_numInts != 3 + n) return -1;
				sync_bodies(c);
				s->arm.body = args->m_ints[1];
				s->arm.n = n;
				for (int j = 0; j < n; j++)
				{
					s->arm.joints[j] = args->m_ints[3 + j];
					s->arm.u_index[j] = u_index_of(c, s->arm.body, s->arm.joints[j]);
					if (s->arm.u_index[j] < 0) return -1;
				}
				if (!readable(c, s->arm.body, s->arm.joints, n)) return -1;
				s->arm.has_law = 0;
				s->active = 1;
				return 0;
			}
			case CMD_MECHANISM:
			{
				if (args->m_numInts < 5) return -1;
				int ns = args->m_ints[4];
				if (ns < 0 || ns > 2 || args->m_numInts != 6 + ns + 2 * (2 * ns + 5)) return -1;
				const int* f = args->m_ints + 6 + ns;  // the doubles, 2 ints each
				sync_bodies(c);
				struct Latch* l = &s->latch;
				l->body = args->m_ints[1];
				l->opening = args->m_ints[2];
				l->handle = args->m_ints[3];
				l->n_springs = ns;
				int both[2] = {0, 1};
				for (int j = 0; j < 2; j++)
				{
					l->u_index[j] = u_index_of(c, l->body, j);
					if (l->u_index[j] < 0) return -1;
				}
				if (!readable(c, l->body, both, 2)) return -1;
				for (int k = 0; k < ns; k++)
				{
					l->spring_joint[k] = args->m_ints[5 + k];
					l->k[k] = D(f + 2 * k);
					l->rest[k] = D(f + 2 * (ns + k));
				}
				l->enabled = args->m_ints[5 + ns];
				l->threshold = D(f + 2 * (2 * ns));
				l->relatch_below = D(f + 2 * (2 * ns + 1));
				l->play = D(f + 2 * (2 * ns + 2));
				l->lower = D(f + 2 * (2 * ns + 3));
				l->upper = D(f + 2 * (2 * ns + 4));
				l->latched = 1;
				s->has_latch = 1;
				return 0;
			}
			case CMD_LAW:
			{
				int n = s->arm.n;
				if (args->m_numInts != 2 || n < 1 || !s->box) return -1;
				const double* box = s->box;
				for (int i = 0; i < n; i++)
				{
					s->arm.bias[i] = box[field_offset("bias", n, 0) + i];
					memcpy(s->arm.gain[i], box + field_offset("gain", n, 0) + 2 * n * i,
						   2 * n * sizeof(double));
				}
				s->arm.has_law = 1;
				s->remaining = args->m_ints[1];
				s->active = 1;
				return 0;
			}
			case CMD_LIMITS:
			{
				int n = s->arm.n;
				if (n < 1 || args->m_numInts != 2 + 2 * 3 * n) return -1;
				const int* f = args->m_ints + 2;
				for (int i = 0; i < n; i++)
				{
					s->arm.onset[i] = D(f + 2 * i);
					s->arm.guard[i] = D(f + 2 * (n + i));
					s->arm.limit[i] = D(f + 2 * (2 * n + i));
				}
				s->arm.guard_on = args->m_ints[1];
				return 0;
			}
			case CMD_LATCH:
			{
				if (args->m_numInts != 3) return -1;
				s->latch.latched = args->m_ints[1];
				s->latch.enabled = args->m_ints[2];
				return 0;
			}
			case CMD_QUERY:
				return s->latch.latched;
			case CMD_BOX:
			{
				int n = s->arm.n;
				if (args->m_numInts != 4 || n < 1) return -1;
				unsigned long long lo = (unsigned int)args->m_ints[1];
				unsigned long long hi = (unsigned int)args->m_ints[2];
				if (!lo && !hi)
				{
					s->box = 0;
					return 0;
				}
				if (args->m_ints[3] < BOX_DOUBLES(n)) return -1;
				s->box = (double*)(uintptr_t)(lo | (hi << 32));
				return 0;
			}
			case CMD_READ:
				if (args->m_numInts != 4 || !s->box || !s->has_latch) return -1;
				return read_state(c, s, args->m_ints[1], args->m_ints[2], args->m_ints[3]);
			case CMD_OFF:
				s->active = 0;
				return 0;
		}
		return -1;
	}
}
