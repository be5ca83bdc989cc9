"""Exact CDR (XCDR1, little endian) of rclpy messages, from their rosidl type description.

Why not ``rclpy.serialization.serialize_message``: its buffer can be a few bytes longer than
the CDR data and its alignment padding is uninitialised memory, so the same message gives
different bytes from run to run and strict readers reject the record.  :func:`exact_cdr`
encodes a message from its rosidl type description (the ``SLOT_TYPES`` every generated rclpy
class carries): exactly the CDR stream, padding zeroed, so equal messages give equal bytes.

Alignment counts from the end of the 4-byte encapsulation header; the encoders pad inline
(``r = (len(buf) - 4) % size``) rather than through a helper: this is the hot path of the
recorder's writer thread.  One encoder per class is built once and cached.
"""

from __future__ import annotations

import struct
import threading
from collections.abc import Callable
from typing import Any

import numpy as np
from rosidl_parser import definition as idl

from act_interface.errors import ActValueError

__all__ = ['exact_cdr']


_CDR_HEADER = b'\x00\x01\x00\x00'    # encapsulation: CDR little endian, options 0
_ZEROS = [bytes(n) for n in range(9)]
_U32 = struct.Struct('<I')
# IDL basic type -> (struct format, size, numpy dtype)
_BASIC = {
    'boolean': ('?', 1, '?'), 'octet': ('B', 1, 'u1'), 'char': ('B', 1, 'u1'),
    'uint8': ('B', 1, 'u1'), 'int8': ('b', 1, 'i1'), 'uint16': ('H', 2, '<u2'),
    'int16': ('h', 2, '<i2'), 'uint32': ('I', 4, '<u4'), 'int32': ('i', 4, '<i4'),
    'uint64': ('Q', 8, '<u8'), 'int64': ('q', 8, '<i8'), 'float': ('f', 4, '<f4'),
    'double': ('d', 8, '<f8'),
}


def _basic_scalar_encoder(typename: str) -> Callable[[bytearray, Any], None]:
    fmt, size, _ = _BASIC[typename]
    pack = struct.Struct('<' + fmt).pack
    if typename == 'octet':         # rclpy: a bytes object of length 1
        def enc(buf, v):
            buf += v if isinstance(v, (bytes, bytearray)) else bytes((v,))
        return enc
    if typename == 'char':          # rclpy: a str of length 1
        def enc(buf, v):
            buf += pack(ord(v) if isinstance(v, str) else v)
        return enc
    if size == 1:
        def enc(buf, v):
            buf += pack(v)
        return enc

    def enc(buf, v):
        r = (len(buf) - 4) % size
        if r:
            buf += _ZEROS[size - r]
        buf += pack(v)
    return enc


def _basic_block_encoder(typename: str) -> Callable[[bytearray, Any], None]:
    """Encode n basic values back to back (no count), aligned once if n > 0."""
    _, size, dtype = _BASIC[typename]
    if typename == 'octet':
        def enc(buf, v):
            buf += b''.join(v) if isinstance(v, (list, tuple)) else bytes(v)
        return enc
    if typename == 'char':
        def enc(buf, v):
            buf += bytes(ord(c) if isinstance(c, str) else c for c in v)
        return enc
    if typename == 'boolean':
        def enc(buf, v):
            buf += bytes(1 if b else 0 for b in v)
        return enc

    if size == 1:
        def enc(buf, v):
            # rclpy keeps uint8[] as array('B'); bytes-like values are taken as they are
            buf += v if isinstance(v, (bytes, bytearray)) else \
                np.asarray(v, dtype=dtype).tobytes()
        return enc

    def enc(buf, v):
        if len(v):
            r = (len(buf) - 4) % size
            if r:
                buf += _ZEROS[size - r]
            buf += np.asarray(v, dtype=dtype).tobytes()
    return enc


def _string_encoder(buf: bytearray, v: str) -> None:
    data = v.encode('utf-8')
    r = (len(buf) - 4) % 4
    if r:
        buf += _ZEROS[4 - r]
    buf += _U32.pack(len(data) + 1)
    buf += data
    buf += b'\x00'


def _nested_encoder(buf: bytearray, v: Any) -> None:
    _encoder_for(type(v))(buf, v)


def _element_encoder(t) -> tuple[Callable[[bytearray, Any], None], Callable | None]:
    """(encoder of one element, encoder of a block of n elements or None) for a type."""
    if isinstance(t, idl.BasicType):
        if t.typename not in _BASIC:
            raise ActValueError(f'CDR of IDL type {t.typename!r} is not supported')
        return _basic_scalar_encoder(t.typename), _basic_block_encoder(t.typename)
    if isinstance(t, idl.AbstractWString):
        raise ActValueError('CDR of wstring fields is not supported')
    if isinstance(t, idl.AbstractString):
        return _string_encoder, None
    if isinstance(t, idl.NamespacedType):
        return _nested_encoder, None
    raise ActValueError(f'CDR of IDL type {t!r} is not supported')


def _field_encoder(t) -> Callable[[bytearray, Any], None]:
    if isinstance(t, idl.AbstractSequence):
        one, block = _element_encoder(t.value_type)

        def enc(buf, v):
            r = (len(buf) - 4) % 4
            if r:
                buf += _ZEROS[4 - r]
            buf += _U32.pack(len(v))
            if block is not None:
                block(buf, v)
            else:
                for item in v:
                    one(buf, item)
        return enc
    if isinstance(t, idl.Array):
        one, block = _element_encoder(t.value_type)
        if block is not None:
            return block

        def enc(buf, v):
            for item in v:
                one(buf, item)
        return enc
    return _element_encoder(t)[0]


_ENCODERS: dict[type, Callable[[bytearray, Any], None]] = {}
_ENCODERS_LOCK = threading.Lock()


def _encoder_for(cls: type) -> Callable[[bytearray, Any], None]:
    enc = _ENCODERS.get(cls)
    if enc is not None:
        return enc
    slot_types = getattr(cls, 'SLOT_TYPES', None)
    if slot_types is None:
        raise ActValueError(f'{cls!r} is not a generated ROS message class')
    names = list(cls.get_fields_and_field_types().keys())
    ops = [(name, _field_encoder(t)) for name, t in zip(names, slot_types)]
    if not ops:
        def enc(buf, msg):          # an empty struct still carries one uint8 in CDR
            buf += b'\x00'
    else:
        getters = [(op, name) for name, op in ops]

        def enc(buf, msg):
            for op, name in getters:
                op(buf, getattr(msg, name))
    with _ENCODERS_LOCK:
        _ENCODERS[cls] = enc
    return enc


def exact_cdr(msg: Any) -> bytes:
    """Serialise an rclpy message to exactly its CDR bytes (XCDR1 little endian).

    The result starts with the 4-byte encapsulation header ``00 01 00 00``, has zeroed
    alignment padding and no trailing bytes; ``rclpy.serialization.deserialize_message`` and
    any strict CDR reader consume it completely.

    :raises ActValueError: the message has a field type this encoder does not handle
        (wstring, long double).
    """
    buf = bytearray(_CDR_HEADER)
    _encoder_for(type(msg))(buf, msg)
    return bytes(buf)
