"""Byte-level writer and reader of the i2a policy file (model_format/SPEC.md).

write_policy(path, metadata, tensors) serialises exactly what the C++ writer
(model_format/policy_writer.cpp) does for the same input, so both produce the
same bytes. It checks the metadata key set and types against SPEC §2 (the
tensor set is checked against the architecture by the C++ reader, which the
tests run on every exported file). read_policy(path) parses a file back, with
the same framing and checksum checks, for tests and for --verify.

Values: bool -> bool, u32 -> int, f32/f64 -> float, string -> str; array keys
take a tuple or list of the element type. Tensors are (name, numpy array)
pairs in file order; float32, float64, int64, int32 and uint8 arrays only.
"""

import os
import struct

import numpy as np
import xxhash

MAGIC = b"I2APOLCY"
VERSION = (1, 2)          # the newest this writer knows (SPEC §5)
# 1.1 adds the architecture "imagine2act_vector_token" (this project's
# variant) and its tensors, 1.2 "imagine2act_goal_anchor" and its embedding;
# files of the 1.0 architectures are written as 1.0.
VECTOR_TOKEN_ARCHITECTURE = "imagine2act_vector_token"
GOAL_ANCHOR_ARCHITECTURE = "imagine2act_goal_anchor"
_MINOR_FOR = {VECTOR_TOKEN_ARCHITECTURE: 1, GOAL_ANCHOR_ARCHITECTURE: 2}


def minor_version_for(metadata) -> int:
    return _MINOR_FOR.get(metadata.get("general.architecture"), 0)
BYTE_ORDER_MARK = 0x01020304
HEADER_SIZE = 128
ALIGNMENT = 64

BOOL, U32, U64, F32, F64, STRING = 1, 2, 3, 4, 5, 6
_VALUE_FORMAT = {BOOL: "<B", U32: "<I", U64: "<Q", F32: "<f", F64: "<d"}

# SPEC §2: key -> (value type, element count; 0 = string of any length).
METADATA_KEYS = {
    "backbone.bn_folded": (BOOL, 1),
    "backbone.layers": (U32, 4),
    "backbone.rgb_mean": (F32, 3),
    "backbone.rgb_std": (F32, 3),
    "backbone.type": (STRING, 0),
    "backbone.width": (U32, 1),
    "diffusion.clip_sample": (BOOL, 1),
    "diffusion.clip_sample_range": (F64, 1),
    "diffusion.inference_steps": (U32, 1),
    "diffusion.position.beta_end": (F64, 1),
    "diffusion.position.beta_schedule": (STRING, 0),
    "diffusion.position.beta_start": (F64, 1),
    "diffusion.prediction_type": (STRING, 0),
    "diffusion.rotation.beta_end": (F64, 1),
    "diffusion.rotation.beta_schedule": (STRING, 0),
    "diffusion.rotation.beta_start": (F64, 1),
    "diffusion.train_timesteps": (U32, 1),
    "diffusion.variance_type": (STRING, 0),
    "encoder.gripper_context_layers": (U32, 1),
    "encoder.vl_attention_layers": (U32, 1),
    "fpn.out_level": (STRING, 0),
    "general.architecture": (STRING, 0),
    "general.exporter_version": (STRING, 0),
    "general.source_name": (STRING, 0),
    "general.source_sha256": (STRING, 0),
    "head.cross_attn_layers": (U32, 1),
    "head.lang_attention_layers": (U32, 1),
    "head.position_self_attn_layers": (U32, 1),
    "head.rotation_self_attn_layers": (U32, 1),
    "head.self_attn_layers": (U32, 1),
    "model.embedding_dim": (U32, 1),
    "model.fps_factor": (U32, 1),
    "model.image_size": (U32, 2),
    "model.instruction_dim": (U32, 1),
    "model.instruction_tokens": (U32, 1),
    "model.nhist": (U32, 1),
    "model.num_cameras": (U32, 1),
    "model.num_heads": (U32, 1),
    "model.quaternion_order": (STRING, 0),
    "model.relative": (BOOL, 1),
    "model.rotation": (STRING, 0),
    "model.transformation_token": (BOOL, 1),
    "model.use_instruction": (BOOL, 1),
    "workspace.bounds": (F64, 6),
    "workspace.bounds_buffer": (F64, 1),
    "workspace.bounds_source": (STRING, 0),
}

_DTYPES = {np.dtype("<f4"): 1, np.dtype("<f8"): 2, np.dtype("<i8"): 3, np.dtype("<i4"): 4, np.dtype("u1"): 5}
_DTYPE_OF_CODE = {code: dt for dt, code in _DTYPES.items()}


class PolicyFileError(ValueError):
    """A policy file or its contents break SPEC.md; the message names what."""


def _align(n):
    return (n + ALIGNMENT - 1) // ALIGNMENT * ALIGNMENT


def _encode_value(key, value):
    vtype, count = METADATA_KEYS[key]
    if vtype == STRING:
        if not isinstance(value, str):
            raise PolicyFileError(f"metadata '{key}': expected str, got {type(value).__name__}")
        data = value.encode("utf-8")
        return vtype, len(data), data
    items = list(value) if count > 1 else [value]
    if len(items) != count:
        raise PolicyFileError(f"metadata '{key}': expected {count} elements, got {len(items)}")
    out = bytearray()
    for item in items:
        if vtype == BOOL:
            if not isinstance(item, (bool, np.bool_)):
                raise PolicyFileError(f"metadata '{key}': expected bool, got {type(item).__name__}")
            item = int(bool(item))
        elif vtype in (U32, U64):
            if isinstance(item, bool) or not isinstance(item, (int, np.integer)):
                raise PolicyFileError(f"metadata '{key}': expected int, got {type(item).__name__}")
            limit = 2**32 if vtype == U32 else 2**64
            if not 0 <= int(item) < limit:
                raise PolicyFileError(f"metadata '{key}': {item} out of range")
            item = int(item)
        else:
            item = float(item)
            if not np.isfinite(item):
                raise PolicyFileError(f"metadata '{key}': must be finite")
        out += struct.pack(_VALUE_FORMAT[vtype], item)
    return vtype, count, bytes(out)


def _plan(metadata, tensors):
    """Checks the inputs and lays the file out (SPEC §1).

    Returns (sections, arrays, file_size, header_fields): `sections` is the
    bytes of [HEADER_SIZE, data_offset) -- metadata, padding, table, padding
    -- and `arrays` the little-endian C-contiguous tensors in file order.
    """
    missing = sorted(set(METADATA_KEYS) - set(metadata))
    unknown = sorted(set(metadata) - set(METADATA_KEYS))
    if missing:
        raise PolicyFileError(f"metadata '{missing[0]}': missing (required by format 1.0)")
    if unknown:
        raise PolicyFileError(f"metadata '{unknown[0]}': unknown key (format 1.0 has a fixed key set)")

    meta = bytearray()
    for key in sorted(metadata, key=lambda k: k.encode("ascii")):
        vtype, count, data = _encode_value(key, metadata[key])
        kb = key.encode("ascii")
        meta += struct.pack("<H", len(kb)) + kb + struct.pack("<BBI", vtype, 0, count) + data

    names = set()
    table = bytearray()
    arrays = []
    offset = 0
    for name, array in tensors:
        if name in names:
            raise PolicyFileError(f"tensor '{name}': duplicate name")
        names.add(name)
        array = np.asarray(array)
        dtype = np.dtype(array.dtype).newbyteorder("<") if array.dtype.byteorder == ">" else np.dtype(array.dtype)
        if dtype not in _DTYPES:
            raise PolicyFileError(f"tensor '{name}': unsupported dtype {array.dtype}")
        if array.ndim > 8 or any(d == 0 for d in array.shape):
            raise PolicyFileError(f"tensor '{name}': shape {array.shape} not storable (ndim <= 8, no zero dims)")
        array = np.ascontiguousarray(array, dtype=dtype.newbyteorder("<"))
        nb = name.encode("ascii")
        table += struct.pack("<H", len(nb)) + nb
        table += struct.pack("<BBBB", _DTYPES[dtype], 0, array.ndim, 0)
        table += struct.pack(f"<{array.ndim}Q", *array.shape)
        table += struct.pack("<QQ", offset, array.nbytes)
        arrays.append(array)
        offset = _align(offset + array.nbytes)

    sections = bytearray(meta)
    sections += bytes(_align(HEADER_SIZE + len(sections)) - HEADER_SIZE - len(sections))
    table_offset = HEADER_SIZE + len(sections)
    sections += table
    sections += bytes(_align(HEADER_SIZE + len(sections)) - HEADER_SIZE - len(sections))
    data_offset = HEADER_SIZE + len(sections)
    file_size = data_offset + offset
    fields = dict(version_minor=minor_version_for(metadata), metadata_size=len(meta), metadata_count=len(metadata), table_offset=table_offset,
                  table_size=len(table), tensor_count=len(arrays), data_offset=data_offset)
    return bytes(sections), arrays, file_size, fields


def _data_chunks(arrays):
    """The data section: each tensor's bytes, then zero padding to 64."""
    for array in arrays:
        yield memoryview(array.reshape(-1)).cast("B")
        pad = _align(array.nbytes) - array.nbytes
        if pad:
            yield bytes(pad)


def _header(fields, file_size, meta_checksum, data_checksum):
    header = MAGIC + struct.pack(
        "<HHIIIQQQQQQQQQQQQ",
        VERSION[0], fields["version_minor"], BYTE_ORDER_MARK, HEADER_SIZE, ALIGNMENT,
        file_size, HEADER_SIZE, fields["metadata_size"], fields["metadata_count"], fields["table_offset"],
        fields["table_size"], fields["tensor_count"], fields["data_offset"], file_size - fields["data_offset"],
        meta_checksum, data_checksum, 0)
    assert len(header) == 120
    return header + struct.pack("<Q", xxhash.xxh64_intdigest(header, seed=0))


def serialize_policy(metadata, tensors):
    """Returns the whole file's bytes (for tests; write_policy streams)."""
    sections, arrays, file_size, fields = _plan(metadata, tensors)
    data = b"".join(bytes(c) for c in _data_chunks(arrays))
    header = _header(fields, file_size, xxhash.xxh64_intdigest(sections, seed=0),
                     xxhash.xxh64_intdigest(data, seed=0))
    return header + sections + data


def write_policy(path, metadata, tensors):
    """Streams the file to disk tensor by tensor, so memory stays at the
    size of the inputs (no second copy of the weights); atomically: a
    temporary file, fsync, rename, never a half file under `path`."""
    sections, arrays, file_size, fields = _plan(metadata, tensors)
    tmp = f"{path}.tmp"
    try:
        with open(tmp, "wb") as f:
            f.write(bytes(HEADER_SIZE))
            f.write(sections)
            data_hash = xxhash.xxh64(seed=0)
            for chunk in _data_chunks(arrays):
                data_hash.update(chunk)
                f.write(chunk)
            f.seek(0)
            f.write(_header(fields, file_size, xxhash.xxh64_intdigest(sections, seed=0), data_hash.intdigest()))
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise
    return file_size


def read_policy(path):
    """Parses a policy file: (metadata dict, {name: ndarray}) in file order.

    Checks framing and checksums (SPEC §4 steps 1-5); the architecture checks
    (step 6) are the C++ reader's.
    """
    with open(path, "rb") as f:
        data = f.read()
    if len(data) < HEADER_SIZE or data[:8] != MAGIC:
        raise PolicyFileError("not an i2a policy file (bad magic or shorter than the header)")
    fields = struct.unpack("<HHIIIQQQQQQQQQQQQQ", data[8:128])
    (vmaj, vmin, bom, hsize, align, file_size, meta_off, meta_size, meta_count, table_off,
     table_size, tensor_count, data_off, data_size, meta_sum, data_sum, flags, header_sum) = fields
    if bom != BYTE_ORDER_MARK or vmaj != VERSION[0] or vmin > VERSION[1] or hsize != HEADER_SIZE or align != ALIGNMENT:
        raise PolicyFileError("unsupported version, byte order, header size or alignment")
    if xxhash.xxh64_intdigest(data[:120], seed=0) != header_sum:
        raise PolicyFileError("header checksum mismatch")
    if file_size != len(data) or data_off + data_size != len(data) or flags != 0:
        raise PolicyFileError("file size fields do not match the file")
    if xxhash.xxh64_intdigest(data[HEADER_SIZE:data_off], seed=0) != meta_sum:
        raise PolicyFileError("metadata/table checksum mismatch")
    if xxhash.xxh64_intdigest(data[data_off:], seed=0) != data_sum:
        raise PolicyFileError("data checksum mismatch")

    metadata = {}
    pos = meta_off
    for _ in range(meta_count):
        (klen,) = struct.unpack_from("<H", data, pos)
        key = data[pos + 2:pos + 2 + klen].decode("ascii")
        pos += 2 + klen
        vtype, _, count = struct.unpack_from("<BBI", data, pos)
        pos += 6
        if vtype == STRING:
            metadata[key] = data[pos:pos + count].decode("utf-8")
            pos += count
            continue
        fmt = _VALUE_FORMAT[vtype]
        size = struct.calcsize(fmt)
        values = [struct.unpack_from(fmt, data, pos + i * size)[0] for i in range(count)]
        pos += count * size
        if vtype == BOOL:
            values = [bool(v) for v in values]
        expected = METADATA_KEYS.get(key, (vtype, count))[1]
        metadata[key] = tuple(values) if expected > 1 else values[0]
    if pos != meta_off + meta_size:
        raise PolicyFileError("metadata section framing is inconsistent")

    tensors = {}
    pos = table_off
    for _ in range(tensor_count):
        (nlen,) = struct.unpack_from("<H", data, pos)
        name = data[pos + 2:pos + 2 + nlen].decode("ascii")
        pos += 2 + nlen
        dtype, layout, ndim, _ = struct.unpack_from("<BBBB", data, pos)
        pos += 4
        shape = struct.unpack_from(f"<{ndim}Q", data, pos)
        pos += 8 * ndim
        offset, size = struct.unpack_from("<QQ", data, pos)
        pos += 16
        if layout != 0 or dtype not in _DTYPE_OF_CODE:
            raise PolicyFileError(f"tensor '{name}': unknown dtype or layout")
        start = data_off + offset
        tensors[name] = np.frombuffer(data, dtype=_DTYPE_OF_CODE[dtype], count=size // _DTYPE_OF_CODE[dtype].itemsize,
                                      offset=start).reshape(shape)
    if pos != table_off + table_size:
        raise PolicyFileError("tensor table framing is inconsistent")
    return metadata, tensors
