"""Benchmark of the recorder's CDR encoder against rosbags' serializer, same run, same messages.

Run: ``python test/benchmarks/bench_cdr.py [--n 20000]`` (after ``source scripts/env.sh``).

The recorder gets rclpy messages (``joint_states``, ``status``, ``act_calls``: the node's
JointState, Status and CommandLog).  Encoding one to CDR, three ways, per message:

- ``exact_cdr``: the recorder's own encoder (:mod:`act_interface.recording.cdr`);
- ``rosbags from rclpy``: what replacing it with rosbags costs: the rclpy message turned into
  the rosbags message of the same type (a generic converter, as the recorder would need), then
  ``Typestore.serialize_cdr``;
- ``rosbags alone``: ``serialize_cdr`` of a ready rosbags message (a floor: the conversion
  left out, which the recorder cannot leave out);
- ``rclpy serialize_message``: for scale (its bytes are not exact, see the cdr module).

Each rosbags result is checked byte for byte against ``exact_cdr``.  The printed table gives
microseconds per message and messages per second (the best of interleaved rounds); the verdict
line compares exact_cdr with "rosbags from rclpy".
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import time

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

from act_interface.ros import env as ros_env  # noqa: E402

ros_env.configure(force_loopback=True)

import numpy as np  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from rosbags.typesys import Stores, get_types_from_msg, get_typestore  # noqa: E402
from rosidl_parser import definition as idl  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from act_interface.recording import exact_cdr, message_definition, type_name_of  # noqa: E402
from act_interface_msgs.msg import Alarm, CommandLog, ReturnId, Status  # noqa: E402

JOINTS = [f'arm_joint_{i}' for i in range(1, 8)] + ['gripper_finger_left', 'gripper_finger_right']
_DTYPES = {'boolean': np.bool_, 'octet': np.uint8, 'char': np.uint8, 'uint8': np.uint8,
           'int8': np.int8, 'uint16': np.uint16, 'int16': np.int16, 'uint32': np.uint32,
           'int32': np.int32, 'uint64': np.uint64, 'int64': np.int64, 'float': np.float32,
           'double': np.float64}


def joint_state(i: int) -> JointState:
    m = JointState()
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(1_765_000_000_000_000_000 + i * 10**6,
                                                        10**9)
    m.header.frame_id = 'arm1/base_link'
    m.name = JOINTS
    m.position = [0.1 * k + 1e-3 * i for k in range(9)]
    m.velocity = [0.01 * k for k in range(9)]
    m.effort = [0.5 * k for k in range(9)]
    return m


def status(i: int) -> Status:
    m = Status(state=3, queue_length=2, queue_depth=16, progress=0.25 + 1e-6 * i,
               joint_pos=[10.0 * k + 1e-3 * i for k in range(6)], gripper_ratio=40.0,
               spd_ratio_joint=50, spd_ratio_cartesian=100, units='mm_deg')
    m.header.frame_id = 'arm1/robot'
    m.car_pos.car_pos.data = [1.0, 0, 0, 300.0, 0, 1.0, 0, 0, 0, 0, 1.0, 500.0 + i * 1e-3]
    m.car_pos.elbow, m.car_pos.struct_flag = 0.0, 5
    m.alarms = [Alarm(code=0x1001, description='soft limit J2', type=1)]
    return m


def command_log(i: int) -> CommandLog:
    req, res = joint_state(i), status(i)
    return CommandLog(operation='movePTPJointAbs',
                      interface_type='act_interface_msgs/srv/MovePTPJointAbs', kind='service',
                      request_cdr=list(exact_cdr(req)), response_cdr=list(exact_cdr(res)),
                      request_text='{joint_pos: [0.0, 10.0, 20.0, 30.0, 40.0, 50.0]}',
                      response_text='{return_id: {id: 0, comment: ok}}',
                      return_id=ReturnId(id=0, comment='ok'), duration_s=0.002)


class RosbagsFromRclpy:
    """rclpy message -> rosbags message of the same type (generic, from the rosidl types)."""

    def __init__(self, store):
        self.store = store
        self._plans: dict[type, tuple] = {}

    def _plan(self, cls: type) -> tuple:
        plan = self._plans.get(cls)
        if plan is None:
            fields = []
            for name, t in zip(cls.get_fields_and_field_types(), cls.SLOT_TYPES):
                if isinstance(t, (idl.AbstractSequence, idl.Array)):
                    vt = t.value_type
                    if isinstance(vt, idl.BasicType):
                        fields.append((name, 'array', _DTYPES[vt.typename]))
                    elif isinstance(vt, idl.NamespacedType):
                        fields.append((name, 'messages', None))
                    else:
                        fields.append((name, 'list', None))
                elif isinstance(t, idl.NamespacedType):
                    fields.append((name, 'message', None))
                else:
                    fields.append((name, 'value', None))
            plan = (self.store.types[type_name_of(cls)], tuple(fields))
            self._plans[cls] = plan
        return plan

    def __call__(self, msg):
        target, fields = self._plan(type(msg))
        values = {}
        for name, how, dtype in fields:
            v = getattr(msg, name)
            if how == 'array':
                v = np.asarray(v, dtype=dtype)
            elif how == 'messages':
                v = [self(x) for x in v]
            elif how == 'list':
                v = list(v)
            elif how == 'message':
                v = self(v)
            values[name] = v
        return target(**values)


def typestore(type_names: list[str]):
    """A rosbags typestore of the bag's own definitions (as the recording's decoder builds it)."""
    store = get_typestore(Stores.EMPTY)
    types = {}
    for name in type_names:
        types.update(get_types_from_msg(message_definition(name), name))
    store.register(types)
    return store


def per_call_us(fn, items) -> float:
    t = time.perf_counter()
    for x in items:
        fn(x)
    return (time.perf_counter() - t) / len(items) * 1e6


def best_of(rounds: int, methods: dict) -> dict[str, float]:
    """``{name: us per message}``, the best of ``rounds`` interleaved rounds (the machine is
    shared: interleaving gives every method the same load, the minimum the least disturbed)."""
    best = {name: float('inf') for name in methods}
    for _ in range(rounds):
        for name, (fn, items) in methods.items():
            best[name] = min(best[name], per_call_us(fn, items))
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--n', type=int, default=20000, help='messages of each topic per round')
    ap.add_argument('--rounds', type=int, default=3, help='interleaved rounds (best kept)')
    a = ap.parse_args(argv)
    topics = {'joint_states': joint_state, 'status': status, 'act_calls': command_log}
    samples = {t: [make(i) for i in range(min(a.n, 2000))] for t, make in topics.items()}
    store = typestore([type_name_of(type(v[0])) for v in samples.values()])
    convert = RosbagsFromRclpy(store)
    load = ' '.join(open('/proc/loadavg').read().split()[:3])
    print(f'CDR of one message, us (messages/s), best of {a.rounds} rounds of {a.n}; load '
          f'average {load}')
    print(f'{"topic":13s} {"exact_cdr":>18s} {"rosbags from rclpy":>20s} {"rosbags alone":>18s} '
          f'{"rclpy serialize":>18s}  identical')
    worst = 0.0
    for topic, msgs in samples.items():
        items = (msgs * (a.n // len(msgs) + 1))[:a.n]
        type_name = type_name_of(type(msgs[0]))
        ready = [convert(m) for m in msgs]
        ready_items = (ready * (a.n // len(ready) + 1))[:a.n]
        same = all(bytes(store.serialize_cdr(convert(m), type_name)) == exact_cdr(m)
                   for m in msgs[:200])
        us = best_of(a.rounds, {
            'ours': (exact_cdr, items),
            'via': (lambda m, t=type_name: store.serialize_cdr(convert(m), t), items),
            'alone': (lambda m, t=type_name: store.serialize_cdr(m, t), ready_items),
            'rclpy': (serialize_message, items)})
        ours, via, alone, rclpy_us = us['ours'], us['via'], us['alone'], us['rclpy']
        worst = max(worst, via / ours)

        def cell(us):
            return f'{us:7.2f} ({1e6 / us:7.0f})'
        print(f'{topic:13s} {cell(ours):>18s} {cell(via):>20s} {cell(alone):>18s} '
              f'{cell(rclpy_us):>18s}  {"yes" if same else "NO"}')
        print(f'cdr {topic}: exact_cdr {ours:.2f} us, rosbags from rclpy {via:.2f} us '
              f'= {via / ours:.2f} x, rosbags alone {alone:.2f} us = {alone / ours:.2f} x, '
              f'rclpy {rclpy_us:.2f} us, identical bytes {"yes" if same else "no"}')
    print(f'verdict: rosbags (from the rclpy messages the recorder gets) takes up to '
          f'{worst:.2f} x exact_cdr\'s time')
    return 0


if __name__ == '__main__':
    sys.exit(main())
