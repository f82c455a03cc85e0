/* The range EKF's arithmetic (rekf_glue.c), called by host/uwbloc/estimate/ekf.py. */
#define REKF_MAX_STATE ...
#define REKF_MAX_READINGS ...
#define REKF_MAX_ANCHORS ...
struct rekf_model {
	int dims;      /* 3, or 2 when z is fixed */
	int orders;    /* 2: position, velocity; 3: and acceleration */
	int offset;    /* a common range offset follows the kinematic states */
	int biases;      /* per-anchor bias states per block (0 or anchors) */
	int bias_blocks; /* blocks of them (0, 1, 2) */
	int n;           /* dims * orders + offset + biases * bias_blocks */
	int anchors;
	double fixed_z;
	double accel_noise;  /* white noise density on the highest derivative */
	double offset_walk;  /* random walk of the offset, m^2/s */
	double bias_tau[2];  /* Gauss-Markov time constant of each block, s (0: constant) */
	double bias_var[2];  /* its stationary variance, m^2 */
	double anchor_xyz[...];
};
struct rekf_gate {
	double gate_long;
	double gate_short;
	double huber_k;
	double bias_gate;
	double bias_gate_long;
	double lam;
	double lam_alpha;
	double lam_min;
	double lam_max;
	double susp_alpha;
	double susp_min_m;
	double susp_inflation;
	int susp_short_max;
	double susp[...];
	double susp_thr[...];
	unsigned char suspect[...];
	double nis;
	int nis_n;
	int trusted;
	int accepted;
	int short_rejects;
	int long_rejects;
};
void rekf_predict(const struct rekf_model *m, double *x, double *p, double dt);
int rekf_update(const struct rekf_model *m, double *x, double *p, const int *rows, const double *d,
		const double *dt, const double *sig2, int count, struct rekf_gate *g, unsigned char *accept,
		double *resid, double *z);
