"""Run inside a subprocess with ASan+UBSan preloaded (test_proto_sanitized.py): drives the
sanitized C decoders, encoders and framing with golden, mutated and random inputs, checking
them against the Python implementation as it goes. `canary` mode performs one deliberate
out-of-bounds read, to prove the sanitizer setup catches one."""
from __future__ import annotations

import importlib
import random
import sys

from cobs import cobs

import uwbloc.protocol as proto
from uwbloc.protocol import FrameReader, ProtocolError

from tests.protocol.proto_helpers import (c_decode, c_decode_link, c_fill, golden, mutations, py_decode,
                                          same_values)


def main(module: str, mode: str) -> int:
    core = importlib.import_module(module)
    ffi, lib = core.ffi, core.lib
    if mode == "canary":
        buf = ffi.new("uint8_t[]", 2)
        print("read", lib.proto_get_u32(buf))  # reads 2 bytes past the end
        return 0
    rnd = random.Random(20240601)
    gold = golden()
    checks = 0
    inputs: list[bytes] = []
    for m in gold["messages"]:
        cls = getattr(proto, m["class"])
        for v in m["vectors"]:
            data = bytes.fromhex(v["hex"])
            cm = ffi.new(f"struct proto_{m['name']} *")
            c_fill(cm, v["values"])
            out = ffi.new("uint8_t[]", cls.SIZE)
            assert getattr(lib, f"proto_{m['name']}_encode")(cm, out, cls.SIZE) == cls.SIZE
            assert bytes(ffi.buffer(out, cls.SIZE)) == data
            inputs += [data] + mutations(data, rnd)
    inputs += [bytes(rnd.randrange(256) for _ in range(rnd.randrange(40))) for _ in range(300)]
    classes = [c for link in proto.MESSAGES.values() for c in link.values()]
    for data in inputs:
        for cls in classes:
            py = py_decode(cls.decode, data, ProtocolError)
            c = c_decode(ffi, lib, cls.NAME, cls, data)
            assert py[0] == c[0] and same_values(py[1], c[1]), (cls.NAME, data.hex(), py, c)
            checks += 1
        for link, by_type in proto.MESSAGES.items():
            py = py_decode(getattr(proto, f"decode_{link}"), data, ProtocolError)
            c = c_decode_link(ffi, lib, link, by_type, data)
            assert py[0] == c[0], (link, data.hex())
            checks += 1
    # COBS and framing over exactly sized buffers.
    frames = [bytes.fromhex(g["frame"]) for g in gold["serial_frames"]]
    for _ in range(300):
        n = rnd.choice([0, 1, 5, 253, 254, 255, 300, 508])
        data = bytes(rnd.choice([0, 1, 0xFF, rnd.randrange(256)]) for _ in range(n))
        cap = n + n // 254 + 1
        out = ffi.new("uint8_t[]", cap)
        k = lib.cobs_encode(data, len(data), out, cap)
        assert bytes(ffi.buffer(out, k)) == cobs.encode(data)
        enc = ffi.new("uint8_t[]", bytes(ffi.buffer(out, k)))
        dec = ffi.new("uint8_t[]", max(n, 1))
        assert lib.cobs_decode(enc, k, dec, n) == n
        junk = ffi.new("uint8_t[]", data or b"\x01")
        lib.cobs_decode(junk, len(data), dec, max(n, 1) // 2)
        lib.crc16_kermit(junk, len(data))
        checks += 1
    rx = ffi.new("struct serial_frame_rx *")
    lib.serial_frame_rx_init(rx)
    msg = ffi.new("uint8_t[]", 1)  # deliveries must respect the caller's cap exactly
    big = ffi.new("uint8_t[]", 64)
    reader = FrameReader(decode=False)
    delivered = []
    stream = bytearray()
    for _ in range(400):
        f = rnd.choice(frames)
        choice = rnd.randrange(5)
        piece = f if choice < 2 else f[: rnd.randrange(1, len(f))] if choice == 2 else \
            bytes(rnd.randrange(256) for _ in range(rnd.randrange(90)))
        stream += piece
    for b in stream:
        rc = lib.serial_frame_rx_push(rx, b, big, 64)
        if rc > 0:
            delivered.append(bytes(ffi.buffer(big, rc)))
        lib.serial_frame_rx_push(ffi.NULL, b, msg, 1)
    assert reader.feed(bytes(stream)) == delivered
    for b in frames[0]:
        lib.serial_frame_rx_push(rx, b, msg, 1)
    print(f"OK {checks} checks, {len(delivered)} frames")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else "fuzz"))
