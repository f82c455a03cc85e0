/* The range EKF's arithmetic in C: prediction, and the robust update of one poll's readings.
 * The model, its configuration and the track's bookkeeping stay in Python (estimate/ekf.py);
 * this only does the numbers, which in numpy cost a dozen wrapper calls per poll on 13 x 13
 * matrices. Host-only (double precision, not part of the firmware core).
 *
 * State: position, velocity (, acceleration) in `dims` axes, then optionally a common range
 * offset (a random walk), then `bias_blocks` blocks of one bias per anchor, each block a
 * first-order Gauss-Markov process (b' = phi b + w, phi = exp(-dt / tau), stationary variance
 * var; tau 0: a constant). A reading of anchor r predicts
 * |p + dt v (+ dt^2/2 a) - a_r| + offset + sum over blocks of b_r. */
#include <math.h>
#include <string.h>

#define REKF_MAX_STATE 28
#define REKF_MAX_READINGS 16
#define REKF_MAX_ANCHORS 16

struct rekf_model {
	int dims;
	int orders;
	int offset;
	int biases;      /* bias states per block (0 or anchors) */
	int bias_blocks; /* 0, 1 or 2 */
	int n;
	int anchors;
	double fixed_z;
	double accel_noise;
	double offset_walk;
	double bias_tau[2];
	double bias_var[2];
	double anchor_xyz[3 * REKF_MAX_ANCHORS];
};

struct rekf_gate {
	double gate_long;  /* reject a reading this many sigmas longer than predicted (NLOS) */
	double gate_short; /* ... or this many shorter (nothing physical reads short: a wrong state) */
	double huber_k;    /* beyond k sigmas a reading's variance grows as |z| / k (0: off) */
	double bias_gate;  /* beyond this many sigmas a reading updates no bias state (0: off) */
	double bias_gate_long; /* the same for readings longer than predicted (0: bias_gate) */
	double lam;     /* noise scale estimate (in/out when adapting): R = lambda sig2, ... */
	double lam_alpha; /* EMA weight of one short-side sample (0: no adaptation) */
	double lam_min; /* ... with lambda clamped to [lam_min, lam_max] (max 0: no limit) */
	double lam_max;
	/* Per-anchor suspicion: a running mean of each anchor's innovation (clipped at +-1.5 susp_min_m,
	 * weight susp_alpha per reading). Longer than max(susp_min_m, 4 of its std), the anchor is
	 * suspect (an NLOS episode, a bias that grew); shorter, only when few anchors are (a moved
	 * anchor). A suspect's readings count susp_inflation times less, until the mean is back
	 * within half that. */
	double susp_alpha;
	double susp_min_m;
	double susp_inflation;
	int susp_short_max; /* at most this many anchors may be suspect for reading short */
	double susp[REKF_MAX_ANCHORS];
	double susp_thr[REKF_MAX_ANCHORS];
	unsigned char suspect[REKF_MAX_ANCHORS];
	double nis;        /* out: sum of min(z^2, gate_short^2) of the trusted readings shorter than predicted */
	int nis_n;         /* out: how many (NLOS never lands on this side: it measures the state alone) */
	int trusted;       /* out: readings of anchors not suspect */
	int accepted;      /* out */
	int short_rejects; /* out: of trusted anchors */
	int long_rejects;  /* out */
};

static const double rekf_fact[4] = {1.0, 1.0, 2.0, 6.0};

static int rekf_kin(const struct rekf_model *m)
{
	return m->dims * m->orders;
}

void rekf_predict(const struct rekf_model *m, double *x, double *p, double dt)
{
	double f[9][9], tmp[9][REKF_MAX_STATE], xn[9];
	int n = m->n, d = m->dims, k = rekf_kin(m), K = m->orders - 1;
	int b0 = k + (m->offset ? 1 : 0);
	double phis[REKF_MAX_STATE];
	for (int i = 0; i < n; i++)
		phis[i] = 1.0;
	for (int j = 0; j < m->bias_blocks; j++) {
		double ph = m->bias_tau[j] > 0.0 ? exp(-dt / m->bias_tau[j]) : 1.0;
		for (int i = 0; i < m->biases; i++)
			phis[b0 + j * m->biases + i] = ph;
	}
	/* F(dt) of the kinematic block: derivative block j feeds block i <= j with dt^(j-i)/(j-i)!;
	 * the offset is kept, the biases decay by phi. */
	memset(f, 0, sizeof f);
	for (int i = 0; i < k; i++)
		f[i][i] = 1.0;
	for (int bi = 0; bi < m->orders; bi++)
		for (int bj = bi + 1; bj < m->orders; bj++)
			for (int a = 0; a < d; a++)
				f[bi * d + a][bj * d + a] = pow(dt, bj - bi) / rekf_fact[bj - bi];
	for (int i = 0; i < k; i++) {
		double s = 0.0;
		for (int j = 0; j < k; j++)
			s += f[i][j] * x[j];
		xn[i] = s;
	}
	memcpy(x, xn, sizeof(double) * (size_t)k);
	for (int i = b0; i < n; i++)
		x[i] *= phis[i];
	/* P = F P F^T, blockwise: rows first (kinematic rows mix, bias rows scale), then columns. */
	for (int i = 0; i < k; i++)
		for (int j = 0; j < n; j++) {
			double s = 0.0;
			for (int c = 0; c < k; c++)
				s += f[i][c] * p[c * n + j];
			tmp[i][j] = s;
		}
	for (int i = 0; i < k; i++)
		memcpy(&p[i * n], tmp[i], sizeof(double) * (size_t)n);
	for (int i = b0; i < n; i++)
		for (int j = 0; j < n; j++)
			p[i * n + j] *= phis[i];
	for (int r = 0; r < n; r++) {
		double row[9];
		for (int j = 0; j < k; j++) {
			double s = 0.0;
			for (int c = 0; c < k; c++)
				s += p[r * n + c] * f[j][c];
			row[j] = s;
		}
		memcpy(&p[r * n], row, sizeof(double) * (size_t)k);
		for (int j = b0; j < n; j++)
			p[r * n + j] *= phis[j];
	}
	/* Q: white noise on derivative K; between blocks i, j: q dt^(2K+1-i-j) / ((K-i)! (K-j)! (2K+1-i-j)) */
	for (int bi = 0; bi <= K; bi++)
		for (int bj = 0; bj <= K; bj++) {
			int pw = 2 * K + 1 - bi - bj;
			double q = m->accel_noise * pow(dt, pw) / (rekf_fact[K - bi] * rekf_fact[K - bj] * pw);
			for (int a = 0; a < d; a++)
				p[(bi * d + a) * n + bj * d + a] += q;
		}
	if (m->offset)
		p[k * n + k] += m->offset_walk * dt;
	for (int j = 0; j < m->bias_blocks; j++)
		for (int i = 0; i < m->biases; i++) {
			int c = b0 + j * m->biases + i;
			if (m->bias_tau[j] > 0.0)
				p[c * n + c] += m->bias_var[j] * (1.0 - phis[c] * phis[c]);
		}
}

/* Readings one at a time, the most consistent first, each gated against the state the ones
 * before it produced (see estimate/ekf.py). Returns the number accepted, or -1 for bad
 * arguments. z[r]: the reading's innovation over its prior std (before this poll's update). */
int rekf_update(const struct rekf_model *m, double *x, double *p, const int *rows, const double *d,
		const double *dt, const double *sig2, int count, struct rekf_gate *g, unsigned char *accept,
		double *resid, double *z)
{
	double h[REKF_MAX_READINGS][REKF_MAX_STATE], dx[REKF_MAX_STATE], nu[REKF_MAX_READINGS];
	double prior[REKF_MAX_READINGS], hph[REKF_MAX_READINGS];
	int order[REKF_MAX_READINGS];
	int nz[REKF_MAX_READINGS][REKF_MAX_STATE], nnz[REKF_MAX_READINGS]; /* H is sparse: its nonzero columns */
	int n = m->n, dm = m->dims, ca = m->orders == 3, k = rekf_kin(m);
	int b0 = k + (m->offset ? 1 : 0);
	if (count <= 0 || count > REKF_MAX_READINGS || n > REKF_MAX_STATE || k > 9)
		return -1;
	double off = m->offset ? x[k] : 0.0;
	double lambda = g->lam; /* the estimate, clamped to [lam_min, lam_max] */
	if (lambda < g->lam_min)
		lambda = g->lam_min;
	if (g->lam_max > 0.0 && lambda > g->lam_max)
		lambda = g->lam_max;
	if (!(lambda > 0.0))
		lambda = 1.0;
	/* Each reading through the motion model at its own time: H = [u, dt u, (dt^2/2 u), (1), (e_r)]. */
	for (int r = 0; r < count; r++) {
		if (rows[r] < 0 || rows[r] >= m->anchors)
			return -1;
		double t = dt[r], h2 = 0.5 * t * t, pos[3], diff[3], rng = 0.0;
		const double *a = &m->anchor_xyz[3 * rows[r]];
		for (int c = 0; c < dm; c++)
			pos[c] = x[c] + t * x[dm + c] + (ca ? h2 * x[2 * dm + c] : 0.0);
		if (dm == 2)
			pos[2] = m->fixed_z;
		for (int c = 0; c < 3; c++) {
			diff[c] = pos[c] - a[c];
			rng += diff[c] * diff[c];
		}
		rng = sqrt(rng);
		if (rng < 1e-9)
			rng = 1e-9;
		memset(h[r], 0, sizeof h[r]);
		for (int c = 0; c < dm; c++) {
			double u = diff[c] / rng;
			h[r][c] = u;
			h[r][dm + c] = t * u;
			if (ca)
				h[r][2 * dm + c] = h2 * u;
		}
		double pred = rng + off;
		if (m->offset)
			h[r][k] = 1.0;
		for (int j = 0; j < m->bias_blocks; j++) {
			int c = b0 + j * m->biases + rows[r];
			h[r][c] = 1.0;
			pred += x[c];
		}
		nu[r] = d[r] - pred;
		nnz[r] = 0;
		for (int c = 0; c < n; c++)
			if (h[r][c] != 0.0)
				nz[r][nnz[r]++] = c;
	}
	for (int r = 0; r < count; r++) {
		double v = 0.0;
		for (int a = 0; a < nnz[r]; a++) {
			int i = nz[r][a];
			double s = 0.0;
			for (int b = 0; b < nnz[r]; b++)
				s += p[i * n + nz[r][b]] * h[r][nz[r][b]];
			v += h[r][i] * s;
		}
		hph[r] = v;
		prior[r] = v + lambda * sig2[r];
		z[r] = nu[r] / sqrt(prior[r]);
		order[r] = r;
	}
	if (g->susp_alpha > 0.0) {
		for (int r = 0; r < count; r++) {
			/* clipped: a lone outlier (an NLOS flash) moves the mean by a bounded step */
			int a = rows[r];
			double clip = 1.5 * g->susp_min_m, v = nu[r] > clip ? clip : (nu[r] < -clip ? -clip : nu[r]);
			double al = g->susp_alpha, thr = 4.0 * sqrt(prior[r] * al / (2.0 - al));
			g->susp[a] += al * (v - g->susp[a]);
			g->susp_thr[a] = thr > g->susp_min_m ? thr : g->susp_min_m;
		}
		/* Long: NLOS or a bias that grew. Short: nothing physical reads short, so either the
		 * state is wrong (then most anchors look short, and excluding them would entrench it)
		 * or this anchor moved or is misplaced in the anchors file (then it is alone). */
		int shorts = 0;
		for (int a = 0; a < m->anchors; a++)
			shorts += g->susp[a] < -g->susp_thr[a];
		for (int a = 0; a < m->anchors; a++) {
			double mean = g->susp[a], thr = g->susp_thr[a];
			if (g->suspect[a])
				g->suspect[a] = fabs(mean) >= 0.5 * thr;
			else
				g->suspect[a] = mean > thr || (mean < -thr && shorts <= g->susp_short_max);
		}
	}
	/* The noise scale from the short side: NLOS only lengthens ranges, so innovations below the
	 * prediction measure the noise alone (E[nu^2 | nu < 0] = HPH^T + lambda_true R). */
	if (g->lam_alpha > 0.0) {
		double lam = g->lam;
		for (int r = 0; r < count; r++) {
			if (nu[r] >= 0.0 || g->suspect[rows[r]])
				continue;
			double sample = (nu[r] * nu[r] - hph[r]) / sig2[r];
			double cap = 25.0 * (lambda > 1.0 ? lambda : 1.0);
			if (sample < 0.0)
				sample = 0.0;
			if (sample > cap)
				sample = cap;
			lam += g->lam_alpha * (sample - lam);
		}
		g->lam = lam;
	}
	for (int a = 1; a < count; a++) { /* insertion sort by |z| */
		int v = order[a], b = a;
		while (b > 0 && fabs(z[order[b - 1]]) > fabs(z[v])) {
			order[b] = order[b - 1];
			b--;
		}
		order[b] = v;
	}
	memset(dx, 0, sizeof dx);
	g->nis = 0.0;
	g->nis_n = g->trusted = g->accepted = g->short_rejects = g->long_rejects = 0;
	for (int r = 0; r < count; r++)
		if (z[r] < 0.0 && !g->suspect[rows[r]]) {
			double cap = g->gate_short * g->gate_short;
			g->nis += z[r] * z[r] < cap ? z[r] * z[r] : cap;
			g->nis_n++;
		}
	for (int q = 0; q < count; q++) {
		int r = order[q];
		int trusted = !g->suspect[rows[r]];
		double phk[REKF_MAX_STATE], sk, innov = nu[r], rr = lambda * sig2[r];
		if (!trusted && g->susp_inflation > 1.0)
			rr *= g->susp_inflation;
		g->trusted += trusted;
		for (int i = 0; i < n; i++) {
			double v = 0.0;
			for (int a = 0; a < nnz[r]; a++)
				v += p[i * n + nz[r][a]] * h[r][nz[r][a]];
			phk[i] = v;
		}
		double hp = 0.0;
		for (int a = 0; a < nnz[r]; a++) {
			int c = nz[r][a];
			hp += h[r][c] * phk[c];
			innov -= h[r][c] * dx[c];
		}
		sk = hp + rr;
		double zz = innov / sqrt(sk);
		accept[r] = 0;
		if (zz > g->gate_long) {
			g->long_rejects++;
			continue;
		}
		if (zz < -g->gate_short) {
			g->short_rejects += trusted;
			continue;
		}
		if (g->huber_k > 0.0 && fabs(zz) > g->huber_k) { /* M-estimation: down-weight by |z| / k */
			rr *= fabs(zz) / g->huber_k;
			sk = hp + rr;
		}
		accept[r] = 1;
		double long_gate = g->bias_gate_long > 0.0 ? g->bias_gate_long : g->bias_gate;
		if (g->bias_gate > 0.0 && (zz < -g->bias_gate || zz > long_gate) && b0 < n) {
			/* A surprising reading moves the track but teaches no bias: a sudden change is far
			 * likelier NLOS than a bias, and if it persists the anchor turns suspect. Schmidt
			 * update with no gain on the bias states: P - K H P - P H^T K^T + K S K^T. */
			for (int i = 0; i < n; i++) {
				double gi = i < b0 ? phk[i] / sk : 0.0;
				dx[i] += gi * innov;
				for (int j = 0; j < n; j++) {
					double gj = j < b0 ? phk[j] / sk : 0.0;
					p[i * n + j] += -gi * phk[j] - phk[i] * gj + gi * gj * sk;
				}
			}
		} else {
			for (int i = 0; i < n; i++) {
				double gi = phk[i] / sk;
				dx[i] += gi * innov;
				for (int j = 0; j < n; j++)
					p[i * n + j] -= gi * phk[j];
			}
		}
		g->accepted++;
	}
	if (g->accepted) {
		for (int i = 0; i < n; i++)
			x[i] += dx[i];
		for (int i = 0; i < n; i++) /* rounding makes P drift from symmetric */
			for (int j = i + 1; j < n; j++)
				p[i * n + j] = p[j * n + i] = 0.5 * (p[i * n + j] + p[j * n + i]);
	}
	for (int r = 0; r < count; r++) {
		double v = nu[r];
		if (g->accepted)
			for (int c = 0; c < n; c++)
				v -= h[r][c] * dx[c];
		resid[r] = v;
	}
	return g->accepted;
}
