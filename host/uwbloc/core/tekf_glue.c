/* The TDoA EKF's arithmetic in C (estimate/tdoa_ekf.py keeps the model's bookkeeping): the
 * constant-velocity prediction and one poll's robust batch update with the pairs' correlated
 * covariance. In numpy the update costs some fifty wrapper calls on matrices of a dozen rows;
 * ten simulated Crazyflies make 630 of them a second. Host-only (double precision, not part of
 * the firmware core). State: x = (position, velocity), P 6 x 6, row-major. */
#include <math.h>
#include <string.h>

#define TEKF_MAX_PAIRS 64 /* a deck latches at most 16 (TDOA_PAIRS); logs and tests may bring more */
#define TEKF_MAX_ANCHORS 16
#define TEKF_N 6

struct tekf_config {
	double accel_noise; /* white-acceleration spectral density, m^2/s^3 */
	double nlos_sigma;  /* delayed-anchor test (0: off) */
	double gate_sigma;
	double huber_k;     /* 0: off */
	int anchors;
	double anchor_xyz[3 * TEKF_MAX_ANCHORS];
};

void tekf_predict(const struct tekf_config *c, double *x, double *p, double dt)
{
	if (dt <= 0.0)
		return;
	double q = c->accel_noise, qpp = q * dt * dt * dt / 3.0, qpv = q * dt * dt / 2.0, qvv = q * dt;
	for (int i = 0; i < 3; i++)
		x[i] += dt * x[i + 3];
	/* P <- F P F' + Q with F = [I dt I; 0 I]: rows i < 3 gain dt times row i + 3, then columns */
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < TEKF_N; j++)
			p[i * TEKF_N + j] += dt * p[(i + 3) * TEKF_N + j];
	for (int i = 0; i < TEKF_N; i++)
		for (int j = 0; j < 3; j++)
			p[i * TEKF_N + j] += dt * p[i * TEKF_N + j + 3];
	for (int i = 0; i < 3; i++) {
		p[i * TEKF_N + i] += qpp;
		p[i * TEKF_N + i + 3] += qpv;
		p[(i + 3) * TEKF_N + i] += qpv;
		p[(i + 3) * TEKF_N + i + 3] += qvv;
	}
}

/* Cholesky factor L (lower, row-major m x m) of a; 0, or -1 when a is not positive definite. */
static int tekf_chol(const double *a, double *l, int m)
{
	for (int i = 0; i < m; i++) {
		for (int j = 0; j <= i; j++) {
			double s = a[i * m + j];
			for (int k = 0; k < j; k++)
				s -= l[i * m + k] * l[j * m + k];
			if (i == j) {
				if (!(s > 0.0))
					return -1;
				l[i * m + i] = sqrt(s);
			} else {
				l[i * m + j] = s / l[j * m + j];
			}
		}
		for (int j = i + 1; j < m; j++)
			l[i * m + j] = 0.0;
	}
	return 0;
}

/* Solve (L L') x = b in place (b: m values). */
static void tekf_chol_solve(const double *l, int m, double *b)
{
	for (int i = 0; i < m; i++) {
		double s = b[i];
		for (int k = 0; k < i; k++)
			s -= l[i * m + k] * b[k];
		b[i] = s / l[i * m + i];
	}
	for (int i = m - 1; i >= 0; i--) {
		double s = b[i];
		for (int k = i + 1; k < m; k++)
			s -= l[k * m + i] * b[k];
		b[i] = s / l[i * m + i];
	}
}

/* h (n) and H (n x 6) of the pairs at state x, each at its own time offset dt[i]. */
static void tekf_model(const struct tekf_config *c, const double *x, const int *ra, const int *rb,
		       const double *dt, int n, double *h, double *hm)
{
	for (int i = 0; i < n; i++) {
		const double *pa = &c->anchor_xyz[3 * ra[i]], *pb = &c->anchor_xyz[3 * rb[i]];
		double da[3], db[3], na = 0.0, nb = 0.0;
		for (int k = 0; k < 3; k++) {
			double at = x[k] + dt[i] * x[k + 3];
			da[k] = at - pa[k];
			db[k] = at - pb[k];
			na += da[k] * da[k];
			nb += db[k] * db[k];
		}
		na = fmax(sqrt(na), 1e-9);
		nb = fmax(sqrt(nb), 1e-9);
		h[i] = nb - na;
		if (hm == NULL)
			continue;
		for (int k = 0; k < 3; k++) {
			double g = db[k] / nb - da[k] / na;
			hm[i * TEKF_N + k] = g;
			hm[i * TEKF_N + k + 3] = g * dt[i];
		}
	}
}

/* S = H P H' + R on the pairs idx[0..m) (scale: their Huber factors, NULL for none). */
static void tekf_innovation_cov(const double *p, const double *hm, const double *r, int n, const int *idx, int m,
				const double *scale, double *s)
{
	double hp[TEKF_MAX_PAIRS][TEKF_N];
	for (int a = 0; a < m; a++)
		for (int j = 0; j < TEKF_N; j++) {
			double v = 0.0;
			for (int k = 0; k < TEKF_N; k++)
				v += hm[idx[a] * TEKF_N + k] * p[k * TEKF_N + j];
			hp[a][j] = v;
		}
	for (int a = 0; a < m; a++)
		for (int b = 0; b < m; b++) {
			double v = 0.0;
			for (int k = 0; k < TEKF_N; k++)
				v += hp[a][k] * hm[idx[b] * TEKF_N + k];
			double rr = r[idx[a] * n + idx[b]];
			if (scale != NULL)
				rr *= sqrt(scale[idx[a]] * scale[idx[b]]);
			s[a * m + b] = v + rr;
		}
}

/* The delayed-anchor test (estimate/tdoa_ekf.py's docstring), on S of all n pairs. */
static void tekf_drop_delayed(const struct tekf_config *c, const int *ra, const int *rb, const double *y,
			      const double *s, int n, unsigned char *use)
{
	if (c->nlos_sigma <= 0.0)
		return;
	for (int round = 0; round < 2; round++) {
		int idx[TEKF_MAX_PAIRS], m = 0;
		for (int i = 0; i < n; i++)
			if (use[i])
				idx[m++] = i;
		if (m < 4)
			return;
		double sk[TEKF_MAX_PAIRS * TEKF_MAX_PAIRS], l[TEKF_MAX_PAIRS * TEKF_MAX_PAIRS];
		for (int a = 0; a < m; a++)
			for (int b = 0; b < m; b++)
				sk[a * m + b] = s[idx[a] * n + idx[b]];
		if (tekf_chol(sk, l, m) < 0)
			return;
		double w[TEKF_MAX_PAIRS];
		for (int a = 0; a < m; a++)
			w[a] = y[idx[a]];
		tekf_chol_solve(l, m, w); /* S^-1 y: then beta_x = c_x' S^-1 y / c_x' S^-1 c_x */
		double worst_t = 0.0;
		int worst = -1;
		for (int x = 0; x < c->anchors; x++) {
			double cx[TEKF_MAX_PAIRS];
			int in = 0;
			for (int a = 0; a < m; a++) {
				cx[a] = (rb[idx[a]] == x ? 1.0 : 0.0) - (ra[idx[a]] == x ? 1.0 : 0.0);
				in += cx[a] != 0.0;
			}
			if (in < 2) /* in one pair only it cannot be told from a bad pair */
				continue;
			double sc[TEKF_MAX_PAIRS], info = 0.0, num = 0.0;
			memcpy(sc, cx, sizeof(double) * (size_t)m);
			tekf_chol_solve(l, m, sc);
			for (int a = 0; a < m; a++) {
				info += cx[a] * sc[a];
				num += cx[a] * w[a];
			}
			double t = num / fmax(info, 1e-18) * sqrt(fmax(info, 0.0));
			if (worst < 0 || t > worst_t) {
				worst_t = t;
				worst = x;
			}
		}
		if (worst < 0 || worst_t <= c->nlos_sigma)
			return;
		for (int i = 0; i < n; i++)
			if (ra[i] == worst || rb[i] == worst)
				use[i] = 0;
	}
}

/* out = a b (b_transposed 0) or a b' (1), 6 x 6, row-major. */
static void tekf_mul6(const double *a, const double *b, int b_transposed, double *out)
{
	for (int i = 0; i < TEKF_N; i++)
		for (int j = 0; j < TEKF_N; j++) {
			double v = 0.0;
			for (int k = 0; k < TEKF_N; k++)
				v += a[i * TEKF_N + k] * (b_transposed ? b[j * TEKF_N + k] : b[k * TEKF_N + j]);
			out[i * TEKF_N + j] = v;
		}
}

/* One poll: pairs (rows into the anchors) at time offsets dt from the state's time, with their
 * covariance r (n x n). use[] out: the pairs accepted; resid[] out: z - h after the update.
 * Returns how many were accepted, or -1 when a matrix was not positive definite (no update). */
int tekf_update(const struct tekf_config *c, double *x, double *p, const int *ra, const int *rb, const double *z,
		const double *dt, const double *r, int n, unsigned char *use, double *resid)
{
	if (n <= 0 || n > TEKF_MAX_PAIRS)
		return n == 0 ? 0 : -1;
	double h[TEKF_MAX_PAIRS], hm[TEKF_MAX_PAIRS * TEKF_N], y[TEKF_MAX_PAIRS];
	double s[TEKF_MAX_PAIRS * TEKF_MAX_PAIRS];
	int all[TEKF_MAX_PAIRS] = {0};
	tekf_model(c, x, ra, rb, dt, n, h, hm);
	for (int i = 0; i < n; i++) {
		y[i] = z[i] - h[i];
		use[i] = 1;
		all[i] = i;
	}
	tekf_innovation_cov(p, hm, r, n, all, n, NULL, s);
	tekf_drop_delayed(c, ra, rb, y, s, n, use);
	double scale[TEKF_MAX_PAIRS];
	int idx[TEKF_MAX_PAIRS], m = 0;
	for (int i = 0; i < n; i++) {
		double nu = fabs(y[i]) / sqrt(fmax(s[i * n + i], 1e-18));
		scale[i] = 1.0;
		if (nu > c->gate_sigma)
			use[i] = 0;
		if (use[i] && c->huber_k > 0.0 && nu > c->huber_k)
			scale[i] = nu / c->huber_k;
		if (use[i])
			idx[m++] = i;
	}
	if (m > 0) {
		double sk[TEKF_MAX_PAIRS * TEKF_MAX_PAIRS], l[TEKF_MAX_PAIRS * TEKF_MAX_PAIRS];
		tekf_innovation_cov(p, hm, r, n, idx, m, scale, sk);
		if (tekf_chol(sk, l, m) < 0)
			return -1;
		/* K' = Sk^-1 Hk P (m x 6), column by column */
		double kt[TEKF_MAX_PAIRS][TEKF_N];
		for (int j = 0; j < TEKF_N; j++) {
			double col[TEKF_MAX_PAIRS];
			for (int a = 0; a < m; a++) {
				double v = 0.0;
				for (int k = 0; k < TEKF_N; k++)
					v += hm[idx[a] * TEKF_N + k] * p[k * TEKF_N + j];
				col[a] = v;
			}
			tekf_chol_solve(l, m, col);
			for (int a = 0; a < m; a++)
				kt[a][j] = col[a];
		}
		for (int j = 0; j < TEKF_N; j++)
			for (int a = 0; a < m; a++)
				x[j] += kt[a][j] * y[idx[a]];
		/* Joseph form: P <- (I - K H) P (I - K H)' + K Rk K' */
		double ikh[TEKF_N][TEKF_N], tmp[TEKF_N][TEKF_N], pn[TEKF_N][TEKF_N];
		for (int i = 0; i < TEKF_N; i++)
			for (int j = 0; j < TEKF_N; j++) {
				double v = i == j ? 1.0 : 0.0;
				for (int a = 0; a < m; a++)
					v -= kt[a][i] * hm[idx[a] * TEKF_N + j];
				ikh[i][j] = v;
			}
		tekf_mul6(&ikh[0][0], p, 0, &tmp[0][0]);
		tekf_mul6(&tmp[0][0], &ikh[0][0], 1, &pn[0][0]);
		double kr[TEKF_N][TEKF_MAX_PAIRS];
		for (int i = 0; i < TEKF_N; i++)
			for (int b = 0; b < m; b++) {
				double v = 0.0;
				for (int a = 0; a < m; a++)
					v += kt[a][i] * r[idx[a] * n + idx[b]] * sqrt(scale[idx[a]] * scale[idx[b]]);
				kr[i][b] = v;
			}
		for (int i = 0; i < TEKF_N; i++)
			for (int j = 0; j < TEKF_N; j++) {
				double v = 0.0;
				for (int b = 0; b < m; b++)
					v += kr[i][b] * kt[b][j];
				p[i * TEKF_N + j] = pn[i][j] + v;
			}
	}
	tekf_model(c, x, ra, rb, dt, n, h, NULL);
	for (int i = 0; i < n; i++)
		resid[i] = z[i] - h[i];
	return m;
}
