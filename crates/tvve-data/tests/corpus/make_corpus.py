"""Writes the hand-made bad inputs of tests/corpus/ and their manifest, expected.tsv.

Each entry is bytes written by hand (pickle opcodes, PNG chunks, sample-cache records) and the
substring of the error that the reader must give for it; tests/corpus.rs checks every file
against the manifest.
Run from anywhere: python3 crates/tvve-data/tests/corpus/make_corpus.py (no third-party modules).
"""

import os
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))

# ---- pickles: (name, bytes, expected substring of the PickleError) ----

FF4 = b"\xff\xff\xff\xff"
FF8 = FF4 * 2


def dtype(code):
    """NumPy's dtype(code, False, True) + BUILD (3, '<', ...), as NumPy pickles it."""
    return (b"cnumpy\ndtype\nX" + struct.pack("<I", len(code)) + code + b"\x89\x88\x87R"
            b"(K\x03X\x01\x00\x00\x00<NNNJ\xff\xff\xff\xffJ\xff\xff\xff\xffK\x00tb")


def ndarray(shape, code, data, build=True):
    """_reconstruct(ndarray, (0,), b'b') + BUILD (1, shape, dtype, False, data)."""
    head = b"cnumpy.core.multiarray\n_reconstruct\ncnumpy\nndarray\nK\x00\x85C\x01b\x87R"
    dims = b"".join(b"K" + bytes([d]) for d in shape)
    state = (b"(K\x01(" + dims + b"t" + dtype(code) + b"\x89C" + bytes([len(data)]) + data + b"t")
    return head + state + (b"b" if build else b"0")


def exploding():
    b = b"\x80\x02N\x85q\x00"
    for i in range(60):
        b += bytes([ord("h"), i, ord("h"), i, 0x86, ord("q"), i + 1])
    return b + b"."


P3 = b"\x80\x03"
PICKLES = [
    ("empty", b"", "truncated input at byte 0: input ended before STOP"),
    ("no_stop", P3 + b"N", "truncated input at byte 3: input ended before STOP"),
    ("protocol_6", b"\x80\x06N.", "unsupported at byte 0"),
    ("unknown_opcode", P3 + b"\xff.", "unknown opcode at byte 2 (opcode 0xff)"),
    ("binunicode_huge_length", P3 + b"X" + FF4, "length 4294967295 but 0 bytes left"),
    ("binunicode_length_past_end", P3 + b"X\x10\x00\x00\x00abc.", "length 16 but 4 bytes left"),
    ("binbytes8_huge_length", b"\x80\x04\x8e" + FF8, "length 18446744073709551615 but 0 bytes left"),
    ("binunicode8_huge_length", b"\x80\x04\x8d" + FF8 + b"N.", "length 18446744073709551615 but 2 bytes left"),
    ("short_binbytes_past_end", P3 + b"C\x05ab", "length 5 but 2 bytes left"),
    ("bytearray8_huge_length", b"\x80\x05\x96" + FF8, "truncated input at byte 2 (opcode 0x96)"),
    ("binfloat_cut", P3 + b"G\x00\x00", "truncated input at byte 2 (opcode 0x47 'G')"),
    ("memo_miss", P3 + b"h\x05.", "memo miss at byte 2 (opcode 0x68 'h'): memo slot 5 is empty"),
    ("long_binget_huge_index", P3 + b"j" + FF4 + b".", "memo slot 4294967295 is empty"),
    ("tuple_without_mark", P3 + b"t.", "stack underflow at byte 2 (opcode 0x74 't')"),
    ("stop_on_empty_stack", P3 + b".", "stack underflow at byte 2 (opcode 0x2e '.')"),
    ("pop_empty_stack", P3 + b"0.", "stack underflow at byte 2 (opcode 0x30 '0')"),
    ("append_to_int", P3 + b"K\x01K\x02a.", "invalid operands at byte 6 (opcode 0x61 'a')"),
    ("setitem_on_list", P3 + b"]K\x01K\x02s.", "SETITEM(S) on a list"),
    ("setitems_odd_count", P3 + b"}(K\x01u.", "odd number of items for key/value pairs"),
    ("reduce_on_int", P3 + b"K\x01K\x02R.", "invalid operands at byte 6 (opcode 0x52 'R')"),
    ("persistent_id", P3 + b"NQ.", "unsupported at byte 3 (opcode 0x51 'Q')"),
    ("out_of_band_buffer", b"\x80\x05\x97.", "unsupported at byte 2 (opcode 0x97)"),
    ("long1_wider_than_64_bits", P3 + b"\x8a\x09" + b"\x00" * 8 + b"\x01.", "unsupported at byte 2 (opcode 0x8a)"),
    ("string_not_utf8", P3 + b"X\x02\x00\x00\x00\xff\xfe.", "string is not UTF-8"),
    ("global_without_newline", b"\x80\x02cnumpy", "no newline after GLOBAL name"),
    ("list_contains_itself", b"\x80\x02]q\x00h\x00a.", "nesting too deep"),
    ("nested_1001_deep", b"\x80\x02]" + b"\x85" * 1001 + b".", "nesting too deep"),
    ("shared_tuples_2_pow_60", exploding(), "value too large"),
    ("ndarray_shape_disagrees", P3 + ndarray([4], b"f8", b"\x00" * 16) + b".", "size mismatch"),
    ("ndarray_object_dtype", P3 + ndarray([2], b"O8", b"\x00" * 16) + b".", "object arrays"),
    ("ndarray_float16", P3 + ndarray([2], b"f2", b"\x00" * 4) + b".", "unsupported"),
    ("ndarray_never_built", P3 + ndarray([2], b"f8", b"\x00" * 16, build=False) + b".", "invalid operands"),
]

# ---- PNGs: (name, bytes, expected substring of the DataError from the depth and mask readers) ----

SIG = b"\x89PNG\r\n\x1a\n"


def chunk(kind, data, crc=None):
    c = zlib.crc32(kind + data) if crc is None else crc
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", c)


def ihdr(w, h, depth=8, color=2, interlace=0):
    return chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, depth, color, 0, 0, interlace))


def rows(w, h, px=b"\x10\x20\x30", filt=0):
    return b"".join(bytes([filt]) + px * w for _ in range(h))


def png(w, h, raw, **kw):
    return SIG + ihdr(w, h, **kw) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")


GOOD = png(2, 2, rows(2, 2))
PNGS = [
    ("empty", b"", "unexpected end of file"),
    ("not_a_png", b"GIF89a\x01\x00\x01\x00", "Invalid PNG signature"),
    ("signature_only", SIG, "unexpected end of file"),
    ("ihdr_bad_crc", SIG + ihdr(2, 2)[:-4] + b"\x00\x00\x00\x00", "CRC error"),
    ("declares_60000x60000", png(60000, 60000, rows(1, 1)), "declares 60000x60000 pixels, more than the 67108864 allowed"),
    ("declares_2147483647x1", png(0x7FFF_FFFF, 1, rows(1, 1)), "declares 2147483647x1 pixels, more than the 67108864 allowed"),
    ("declares_4000x4000_in_70_bytes", png(4000, 4000, rows(1, 1)), "-byte file can hold"),
    ("width_zero", png(0, 2, b""), "Invalid image dimensions"),
    ("bit_depth_3", png(2, 2, rows(2, 2), depth=3), "Invalid bit depth 3"),
    ("color_type_5", png(2, 2, rows(2, 2), color=5), "Invalid color type 5"),
    ("interlace_method_7", png(2, 2, rows(2, 2), interlace=7), "Unknown interlace method 7"),
    ("grayscale", png(2, 2, rows(2, 2, px=b"\x80"), color=0), "expected an RGB image, got Grayscale"),
    ("palette_without_plte", png(2, 2, rows(2, 2, px=b"\x00"), color=3), "Missing palette of indexed image"),
    ("idat_missing", SIG + ihdr(2, 2) + chunk(b"IEND", b""), "IDAT or fdAT chunk is missing"),
    ("idat_not_zlib", SIG + ihdr(2, 2) + chunk(b"IDAT", b"\x00\x01\x02\x03") + chunk(b"IEND", b""), "Corrupt deflate stream"),
    ("idat_too_short", SIG + ihdr(2, 2) + chunk(b"IDAT", zlib.compress(rows(2, 1))) + chunk(b"IEND", b""), "does not have enough data"),
    ("filter_type_9", png(2, 2, rows(2, 2, filt=9)), "Unknown filter method 9"),
    ("cut_in_idat", GOOD[: len(GOOD) - 20], "unexpected end of file"),
    ("idat_length_2_pow_31", SIG + ihdr(2, 2) + struct.pack(">I", 0x8000_0000) + b"IDAT" + zlib.compress(rows(2, 2)), "unexpected end of file"),
    ("text_length_2_pow_31", SIG + ihdr(2, 2) + struct.pack(">I", 0x7FFF_FFFF) + b"tEXt" + b"key\x00value", "unexpected end of file"),
    ("iccp_length_2_pow_31", SIG + ihdr(2, 2) + struct.pack(">I", 0x7FFF_FFFF) + b"iCCP" + b"key\x00\x00" + zlib.compress(b"x" * 100), "unexpected end of file"),
    ("unknown_critical_chunk", SIG + ihdr(2, 2) + chunk(b"ABCD", b"") + chunk(b"IDAT", zlib.compress(rows(2, 2))) + chunk(b"IEND", b""), "Unrecognized critical chunk"),
    ("depth_all_zero", png(2, 2, rows(2, 2, px=b"\x00\x00\x00")), "depth image is all zero"),
]


# ---- sample caches: (name, bytes, expected substring of the DataError::Cache) ----

M64 = (1 << 64) - 1


def checksum(data):
    """cache.rs's checksum: multiply-rotate over little-endian 8-byte words, then the rest."""
    k, h = 0x9E3779B97F4A7C15, 0xCBF29CE484222325 ^ len(data)

    def step(h, w):
        h = ((h ^ w) * k) & M64
        return ((h << 29) | (h >> 35)) & M64
    n = len(data) // 8 * 8
    for i in range(0, n, 8):
        h = step(h, struct.unpack("<Q", data[i:i + 8])[0])
    for b in data[n:]:
        h = step(h, b)
    return h


def s32(text):
    return struct.pack("<I", len(text)) + text


def sample_body(points=2, lo=(0.0, 0.0, 0.0), step=(0.01, 0.01, 0.01), n=None):
    """A record body as cache.rs encodes a sample: task, variation, instructions, frame,
    keyframe, step, proprio, action, then the cloud (count, lo, step, u16 xyz, u8 rgb)."""
    body = s32(b"close_jar") + struct.pack("<q", 0) + struct.pack("<I", 1) + s32(b"close the jar")
    body += struct.pack("<III", 4, 9, 2) + struct.pack("<3f", 1.0, 0.04, 0.04)
    body += struct.pack("<9d", 0.1, -0.2, 0.9, 0, 1, 0, 0, 1, 0)
    body += struct.pack("<I", points if n is None else n) + struct.pack("<6f", *lo, *step)
    return body + b"\x01\x00" * 3 * points + b"\x80" * 3 * points


def record(body, length=None, sum_=None):
    return (struct.pack("<Q", len(body) if length is None else length)
            + struct.pack("<Q", checksum(body) if sum_ is None else sum_) + body)


def cache(records, magic=b"TVVESMPL", version=3, count=None, payload=None, table_sum=None, offsets=None):
    if offsets is None:
        offsets, at = [], 8 * len(records)
        for r in records:
            offsets.append(at)
            at += len(r)
    table = b"".join(struct.pack("<Q", o) for o in offsets)
    body = table + b"".join(records)
    head = magic + struct.pack("<II", version, len(records) if count is None else count)
    head += struct.pack("<Q", len(body) if payload is None else payload)
    head += struct.pack("<Q", checksum(table) if table_sum is None else table_sum)
    return head + body


GOOD_RECORD = record(sample_body())
CACHES = [
    ("empty", b"", "not a tvve sample cache"),
    ("wrong_magic", cache([GOOD_RECORD], magic=b"TVVEJUNK"), "not a tvve sample cache"),
    ("version_2", cache([GOOD_RECORD], version=2), "cache version 2, this build reads 3"),
    ("payload_length_wrong", cache([GOOD_RECORD], payload=1000), "truncated: header says 1000 payload bytes"),
    ("count_2_pow_32_minus_1", cache([GOOD_RECORD], count=0xFFFF_FFFF), "truncated: header says"),
    ("index_checksum_wrong", cache([GOOD_RECORD], table_sum=12345), "checksum mismatch in the sample index"),
    ("offset_past_end", cache([GOOD_RECORD], offsets=[1 << 40]), "sample 0 is truncated"),
    ("record_length_2_pow_64_minus_1", cache([record(sample_body(), length=M64)]), "sample 0 is truncated"),
    ("record_checksum_wrong", cache([record(sample_body(), sum_=7)]), "sample 0: checksum mismatch"),
    ("point_count_2_pow_32_minus_1", cache([record(sample_body(n=0xFFFF_FFFF))]), "sample 0 is malformed"),
    ("task_length_2_pow_32_minus_1", cache([record(struct.pack("<I", 0xFFFF_FFFF) + sample_body()[4:])]),
     "sample 0 is malformed"),
    ("second_sample_cut", cache([GOOD_RECORD, GOOD_RECORD[:-5]]), "sample 1 is truncated"),
    # Found by the fuzzer (with the checksums recomputed): a NaN quantiser step, or one whose
    # top level overflows, decoded into non-finite points.
    ("quantiser_nan", cache([record(sample_body(step=(0.01, float("nan"), 0.01)))]), "sample 0 is malformed"),
    ("quantiser_top_inf", cache([record(sample_body(lo=(3e38, 0, 0), step=(1e35, 0.01, 0.01)))]),
     "sample 0 is malformed"),
]


def main():
    lines = ["# file\tparser\texpected error substring (written by make_corpus.py)"]
    for sub, entries, parser in (("pickle", PICKLES, "pickle"), ("png", PNGS, "png"),
                                 ("cache", CACHES, "cache")):
        os.makedirs(os.path.join(HERE, sub), exist_ok=True)
        for old in os.listdir(os.path.join(HERE, sub)):
            os.remove(os.path.join(HERE, sub, old))
        for name, data, expected in entries:
            ext = {"pickle": "pkl", "png": "png", "cache": "tvvecache"}[parser]
            rel = f"{sub}/{name}.{ext}"
            with open(os.path.join(HERE, rel), "wb") as f:
                f.write(data)
            # An all-zero image is a valid mask; only the depth reader refuses it.
            kind = "depth" if name == "depth_all_zero" else parser
            lines.append(f"{rel}\t{kind}\t{expected}")
    with open(os.path.join(HERE, "expected.tsv"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print(f"{len(PICKLES)} pickles, {len(PNGS)} PNGs, {len(CACHES)} caches")


if __name__ == "__main__":
    main()
