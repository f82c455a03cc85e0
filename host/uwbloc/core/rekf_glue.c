/* The range EKF's arithmetic in C: prediction, and the gated update of one poll's readings.
 * The model, its configuration and the track's bookkeeping stay in Python (estimate/ekf.py);
 * this only does the numbers, which in numpy cost a dozen wrapper calls per poll on 7 x 7
 * matrices. Host-only (double precision, not part of the firmware core). */
#include <math.h>
#include <string.h>

#define REKF_MAX_STATE 10
#define REKF_MAX_READINGS 16

struct rekf_model {
	int dims;
	int orders;
	int offset;
	int n;
	double fixed_z;
	double accel_noise;
	double offset_walk;
};

static const double rekf_fact[4] = {1.0, 1.0, 2.0, 6.0};

/* F(dt): each derivative block j feeds block i <= j with dt^(j-i) / (j-i)!. */
static void rekf_transition(const struct rekf_model *m, double dt, double f[REKF_MAX_STATE][REKF_MAX_STATE])
{
	int n = m->n, d = m->dims;
	memset(f, 0, sizeof(double) * REKF_MAX_STATE * REKF_MAX_STATE);
	for (int i = 0; i < n; i++)
		f[i][i] = 1.0;
	for (int bi = 0; bi < m->orders; bi++)
		for (int bj = bi + 1; bj < m->orders; bj++)
			for (int k = 0; k < d; k++)
				f[bi * d + k][bj * d + k] = pow(dt, bj - bi) / rekf_fact[bj - bi];
}

void rekf_predict(const struct rekf_model *m, double *x, double *p, double dt)
{
	double f[REKF_MAX_STATE][REKF_MAX_STATE], fp[REKF_MAX_STATE][REKF_MAX_STATE], xn[REKF_MAX_STATE];
	int n = m->n, d = m->dims, K = m->orders - 1;
	rekf_transition(m, dt, f);
	for (int i = 0; i < n; i++) {
		double s = 0.0;
		for (int j = 0; j < n; j++)
			s += f[i][j] * x[j];
		xn[i] = s;
	}
	memcpy(x, xn, sizeof(double) * (size_t)n);
	for (int i = 0; i < n; i++) /* FP = F P */
		for (int j = 0; j < n; j++) {
			double s = 0.0;
			for (int k = 0; k < n; k++)
				s += f[i][k] * p[k * n + j];
			fp[i][j] = s;
		}
	for (int i = 0; i < n; i++) /* P = FP F^T */
		for (int j = 0; j < n; j++) {
			double s = 0.0;
			for (int k = 0; k < n; k++)
				s += fp[i][k] * f[j][k];
			p[i * n + j] = s;
		}
	/* Q: white noise on derivative K; between blocks i, j: q dt^(2K+1-i-j) / ((K-i)! (K-j)! (2K+1-i-j)) */
	for (int bi = 0; bi <= K; bi++)
		for (int bj = 0; bj <= K; bj++) {
			int pw = 2 * K + 1 - bi - bj;
			double q = m->accel_noise * pow(dt, pw) / (rekf_fact[K - bi] * rekf_fact[K - bj] * pw);
			for (int k = 0; k < d; k++)
				p[(bi * d + k) * n + bj * d + k] += q;
		}
	if (m->offset)
		p[(n - 1) * n + n - 1] += m->offset_walk * dt;
}

/* Solve S X = B for X (S SPD, count x count; B count x n) by Cholesky, in place in B. */
static int rekf_solve(double s[REKF_MAX_READINGS][REKF_MAX_READINGS], int count,
		      double b[REKF_MAX_READINGS][REKF_MAX_STATE], int n)
{
	for (int j = 0; j < count; j++) {
		double v = s[j][j];
		for (int k = 0; k < j; k++)
			v -= s[j][k] * s[j][k];
		if (!(v > 0.0))
			return -1;
		s[j][j] = sqrt(v);
		for (int i = j + 1; i < count; i++) {
			double w = s[i][j];
			for (int k = 0; k < j; k++)
				w -= s[i][k] * s[j][k];
			s[i][j] = w / s[j][j];
		}
	}
	for (int c = 0; c < n; c++) {
		for (int i = 0; i < count; i++) { /* L y = b */
			double v = b[i][c];
			for (int k = 0; k < i; k++)
				v -= s[i][k] * b[k][c];
			b[i][c] = v / s[i][i];
		}
		for (int i = count - 1; i >= 0; i--) { /* L^T x = y */
			double v = b[i][c];
			for (int k = i + 1; k < count; k++)
				v -= s[k][i] * b[k][c];
			b[i][c] = v / s[i][i];
		}
	}
	return 0;
}

int rekf_update(const struct rekf_model *m, double *x, double *p, const double *anchors,
		const double *d, const double *dt, const double *sig2, int count, double gate2,
		unsigned char *accept, double *resid)
{
	double h[REKF_MAX_READINGS][REKF_MAX_STATE], hp[REKF_MAX_READINGS][REKF_MAX_STATE];
	double s[REKF_MAX_READINGS][REKF_MAX_READINGS], kt[REKF_MAX_READINGS][REKF_MAX_STATE];
	double nu[REKF_MAX_READINGS], prior[REKF_MAX_READINGS], dx[REKF_MAX_STATE];
	int n = m->n, dm = m->dims, ca = m->orders == 3;
	if (count <= 0 || count > REKF_MAX_READINGS || n > REKF_MAX_STATE)
		return -1;
	double off = m->offset ? x[n - 1] : 0.0;
	/* Each reading through the motion model at its own time: H = [u, dt u, (dt^2/2 u), (1)]. */
	for (int r = 0; r < count; r++) {
		double t = dt[r], h2 = 0.5 * t * t, pos[3], diff[3], rng = 0.0;
		for (int k = 0; k < dm; k++)
			pos[k] = x[k] + t * x[dm + k] + (ca ? h2 * x[2 * dm + k] : 0.0);
		if (dm == 2)
			pos[2] = m->fixed_z;
		for (int k = 0; k < 3; k++) {
			diff[k] = pos[k] - anchors[3 * r + k];
			rng += diff[k] * diff[k];
		}
		rng = sqrt(rng);
		if (rng < 1e-9)
			rng = 1e-9;
		memset(h[r], 0, sizeof h[r]);
		for (int k = 0; k < dm; k++) {
			double u = diff[k] / rng;
			h[r][k] = u;
			h[r][dm + k] = t * u;
			if (ca)
				h[r][2 * dm + k] = h2 * u;
		}
		if (m->offset)
			h[r][n - 1] = 1.0;
		nu[r] = d[r] - rng - off;
	}
	int all_fit = 1;
	for (int r = 0; r < count; r++) {
		for (int j = 0; j < n; j++) {
			double v = 0.0;
			for (int k = 0; k < n; k++)
				v += h[r][k] * p[k * n + j];
			hp[r][j] = v;
		}
		double v = sig2[r];
		for (int k = 0; k < n; k++)
			v += hp[r][k] * h[r][k];
		prior[r] = v;
		if (nu[r] * nu[r] > gate2 * v)
			all_fit = 0;
	}
	int accepted = 0;
	if (all_fit) {
		/* All at once, kept only if every reading still fits afterwards. */
		for (int a = 0; a < count; a++)
			for (int b = 0; b < count; b++) {
				double v = a == b ? sig2[a] : 0.0;
				for (int k = 0; k < n; k++)
					v += hp[a][k] * h[b][k];
				s[a][b] = v;
			}
		memcpy(kt, hp, sizeof kt);
		if (rekf_solve(s, count, kt, n) == 0) {
			for (int j = 0; j < n; j++) {
				double v = 0.0;
				for (int r = 0; r < count; r++)
					v += nu[r] * kt[r][j];
				dx[j] = v;
			}
			int fits = 1;
			for (int r = 0; r < count && fits; r++) {
				double post = nu[r];
				for (int k = 0; k < n; k++)
					post -= h[r][k] * dx[k];
				fits = post * post <= gate2 * sig2[r];
			}
			if (fits) {
				for (int i = 0; i < n; i++)
					for (int j = 0; j < n; j++) {
						double v = 0.0;
						for (int r = 0; r < count; r++)
							v += hp[r][i] * kt[r][j];
						p[i * n + j] -= v;
					}
				for (int r = 0; r < count; r++)
					accept[r] = 1;
				accepted = count;
			}
		}
	}
	if (!accepted) {
		/* One at a time, the most consistent first, each gated against the state the ones
		 * before it produced (see estimate/ekf.py). */
		int order[REKF_MAX_READINGS];
		for (int r = 0; r < count; r++)
			order[r] = r;
		for (int a = 1; a < count; a++) { /* insertion sort by nu^2 / prior variance */
			int v = order[a], b = a;
			while (b > 0 && nu[order[b - 1]] * nu[order[b - 1]] / prior[order[b - 1]] > nu[v] * nu[v] / prior[v]) {
				order[b] = order[b - 1];
				b--;
			}
			order[b] = v;
		}
		memset(dx, 0, sizeof dx);
		for (int q = 0; q < count; q++) {
			int r = order[q];
			double phk[REKF_MAX_STATE], sk = sig2[r], innov = nu[r];
			for (int i = 0; i < n; i++) {
				double v = 0.0;
				for (int k = 0; k < n; k++)
					v += p[i * n + k] * h[r][k];
				phk[i] = v;
				sk += h[r][i] * v;
				innov -= h[r][i] * dx[i];
			}
			accept[r] = innov * innov <= gate2 * sk;
			if (!accept[r])
				continue;
			for (int i = 0; i < n; i++) {
				double g = phk[i] / sk;
				dx[i] += g * innov;
				for (int j = 0; j < n; j++)
					p[i * n + j] -= g * phk[j];
			}
			accepted++;
		}
	}
	if (accepted) {
		for (int i = 0; i < n; i++)
			x[i] += dx[i];
		for (int i = 0; i < n; i++) /* rounding makes P drift from symmetric */
			for (int j = i + 1; j < n; j++)
				p[i * n + j] = p[j * n + i] = 0.5 * (p[i * n + j] + p[j * n + i]);
	}
	for (int r = 0; r < count; r++) {
		double v = nu[r];
		if (accepted)
			for (int k = 0; k < n; k++)
				v -= h[r][k] * dx[k];
		resid[r] = v;
	}
	return accepted;
}
