/* The range EKF's arithmetic (rekf_glue.c), called by host/uwbloc/estimate/ekf.py. */
#define REKF_MAX_STATE ...
#define REKF_MAX_READINGS ...
struct rekf_model {
	int dims;      /* 3, or 2 when z is fixed */
	int orders;    /* 2: position, velocity; 3: and acceleration */
	int offset;    /* a common range offset is the last state */
	int n;         /* dims * orders + offset */
	double fixed_z;
	double accel_noise; /* white noise density on the highest derivative */
	double offset_walk; /* random walk of the offset, m^2/s */
};
void rekf_predict(const struct rekf_model *m, double *x, double *p, double dt);
int rekf_update(const struct rekf_model *m, double *x, double *p, const double *anchors,
		const double *d, const double *dt, const double *sig2, int count, double gate2,
		unsigned char *accept, double *resid);
