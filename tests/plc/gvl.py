"""The default GVL_Twin symbols (docs/plc.md) as pyads' test server holds
them: name, ADS type, PLC type, bytes. Shared by the ADS tests."""
from pyads import constants

LREAL, BOOL, UDINT = constants.ADST_REAL64, constants.ADST_BIT, constants.ADST_UINT32

# the commands and the sensors
SYMBOLS = [
    ("GVL_Twin.aValveCmd", LREAL, "ARRAY [0..3] OF LREAL", 32),
    ("GVL_Twin.aValveEnable", BOOL, "ARRAY [0..3] OF BOOL", 4),
    ("GVL_Twin.nHeartbeat", UDINT, "UDINT", 4),
    ("GVL_Twin.fSimTime", LREAL, "LREAL", 8),
    ("GVL_Twin.aJointDeg", LREAL, "ARRAY [0..2] OF LREAL", 24),
    ("GVL_Twin.aStroke", LREAL, "ARRAY [0..3] OF LREAL", 32),
    ("GVL_Twin.aStrokeRate", LREAL, "ARRAY [0..3] OF LREAL", 32),
    ("GVL_Twin.aPressureA", LREAL, "ARRAY [0..3] OF LREAL", 32),
    ("GVL_Twin.aPressureB", LREAL, "ARRAY [0..3] OF LREAL", 32),
    ("GVL_Twin.fRopeTension", LREAL, "LREAL", 8),
    ("GVL_Twin.aHookPos", LREAL, "ARRAY [0..2] OF LREAL", 24),
    ("GVL_Twin.aMru", LREAL, "ARRAY [0..5] OF LREAL", 48),
]
# forces mode (--ads-plant mechanics)
FORCE_SYMBOL = ("GVL_Twin.aForce", LREAL, "ARRAY [0..3] OF LREAL", 32)
# the tool-point symbols (a scene with [control])
TOOL_SYMBOLS = [
    ("GVL_Twin.nToolMode", UDINT, "UDINT", 4),
    ("GVL_Twin.nToolFrame", UDINT, "UDINT", 4),
    ("GVL_Twin.aToolTarget", LREAL, "ARRAY [0..2] OF LREAL", 24),
    ("GVL_Twin.aToolTargetVel", LREAL, "ARRAY [0..2] OF LREAL", 24),
    ("GVL_Twin.aToolPoint", LREAL, "ARRAY [0..2] OF LREAL", 24),
]
