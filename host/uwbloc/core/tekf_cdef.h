/* The TDoA EKF's arithmetic (tekf_glue.c), called by host/uwbloc/estimate/tdoa_ekf.py. */
#define TEKF_MAX_PAIRS ...
#define TEKF_MAX_ANCHORS ...
struct tekf_config {
	double accel_noise;
	double nlos_sigma;
	double gate_sigma;
	double huber_k;
	int anchors;
	double anchor_xyz[...];
};
void tekf_predict(const struct tekf_config *c, double *x, double *p, double dt);
int tekf_update(const struct tekf_config *c, double *x, double *p, const int *ra, const int *rb, const double *z,
		const double *dt, const double *r, int n, unsigned char *use, double *resid);
