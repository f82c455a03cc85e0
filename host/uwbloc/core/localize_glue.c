/* The base station's serial sink as a Python callback: the simulator frames what the C bridge
 * sends with the C framing and writes it to its serial port. */
static int py_base_sink_send(void *, const uint8_t *, size_t);

static int uwbloc_py_base_bridge_init(struct base_bridge *b, const struct base_bridge_config *cfg,
				      struct radio radio, void *user)
{
	struct base_sink sink = {py_base_sink_send, user};
	return base_bridge_init(b, cfg, radio, sink);
}
