"""The ctypes mirrors of cranetwin's iceoryx2 message layouts (docs/ipc.md,
layout version 3) and the service opening both example clients use.

The payload type names match the Rust side's (`cranetwin.CommandMsg.v3`, …),
so iceoryx2 connects the Python and Rust ends of each service.
"""

import ctypes

import iceoryx2 as iox2

LAYOUT_VERSION = 3


class ValveCommand(ctypes.Structure):
    _fields_ = [("command", ctypes.c_double), ("enabled", ctypes.c_uint32), ("reserved", ctypes.c_uint32)]


class CommandMsg(ctypes.Structure):
    _fields_ = [
        ("layout_version", ctypes.c_uint32),
        ("steps", ctypes.c_uint32),
        ("sequence", ctypes.c_uint64),
        ("sender_time_ns", ctypes.c_uint64),
        ("valves", ValveCommand * 4),  # main, knuckle, slew, winch
    ]

    @staticmethod
    def type_name() -> str:
        return "cranetwin.CommandMsg.v3"


class ToolPointMsg(ctypes.Structure):
    _fields_ = [
        ("layout_version", ctypes.c_uint32),
        ("mode", ctypes.c_uint32),  # 0 off, 1 hold, 2 compensate
        ("frame", ctypes.c_uint32),  # 0 vessel, 1 world, 2 supply deck, 3 supply heave
        ("reserved", ctypes.c_uint32),
        ("sequence", ctypes.c_uint64),
        ("sender_time_ns", ctypes.c_uint64),
        ("position_m", ctypes.c_double * 3),
        ("velocity_m_s", ctypes.c_double * 3),
    ]

    @staticmethod
    def type_name() -> str:
        return "cranetwin.ToolPointMsg.v3"


class ActuatorState(ctypes.Structure):
    _fields_ = [
        (name, ctypes.c_double)
        for name in (
            "command", "opening", "pressure_a_pa", "pressure_b_pa", "flow_a_m3_s",
            "flow_b_m3_s", "position", "velocity", "force",
        )
    ]


class StateMsg(ctypes.Structure):
    _fields_ = [
        ("layout_version", ctypes.c_uint32),
        ("watchdog_tripped", ctypes.c_uint32),
        ("step", ctypes.c_uint64),
        ("sim_time_s", ctypes.c_double),
        ("command_sequence", ctypes.c_uint64),
        ("command_sender_time_ns", ctypes.c_uint64),
        ("rejected_commands", ctypes.c_uint64),
        ("actuators", ActuatorState * 4),
        ("boom_angle_rad", ctypes.c_double),
        ("jib_angle_rad", ctypes.c_double),
        ("slew_angle_rad", ctypes.c_double),
        ("tool_point_m", ctypes.c_double * 3),
        ("vessel_surge_m", ctypes.c_double),
        ("vessel_sway_m", ctypes.c_double),
        ("vessel_heave_m", ctypes.c_double),
        ("vessel_roll_rad", ctypes.c_double),
        ("vessel_pitch_rad", ctypes.c_double),
        ("vessel_yaw_rad", ctypes.c_double),
        ("has_hoist", ctypes.c_uint32),
        ("payload_contact", ctypes.c_uint32),
        ("rope_length_m", ctypes.c_double),
        ("rope_tension_n", ctypes.c_double),
        ("hook_m", ctypes.c_double * 3),
        ("hook_vessel_m", ctypes.c_double * 3),
        ("landings", ctypes.c_uint64),
        ("supply_pressure_pa", ctypes.c_double),
        ("pump_flow_m3_s", ctypes.c_double),
    ]

    @staticmethod
    def type_name() -> str:
        return "cranetwin.StateMsg.v3"


def open_service(node, instance, topic, payload):
    """The publish-subscribe service `cranetwin/INSTANCE/TOPIC` with the twin's settings."""
    name = iox2.ServiceName.new(f"cranetwin/{instance}/{topic}")
    builder = node.service_builder(name).publish_subscribe(payload)
    return builder.subscriber_max_buffer_size(64).history_size(1).open_or_create()
