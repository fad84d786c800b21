(* The twin's symbols, as a TwinCAT 3 global variable list: add a GVL named
   GVL_Twin to the PLC project (PLC > Add > Global Variable List) and paste
   this between VAR_GLOBAL and END_VAR. Drive order: main, knuckle, slew,
   winch. SI units; docs/plc.md has the table. *)
VAR_GLOBAL
    (* PLC -> twin *)
    aValveCmd     : ARRAY [0..3] OF LREAL;   (* spool commands, -1..1 *)
    aValveEnable  : ARRAY [0..3] OF BOOL;    (* FALSE = neutral *)
    nHeartbeat    : UDINT;                   (* +1 every PLC cycle: watchdog and lockstep clock *)
    aForce        : ARRAY [0..3] OF LREAL;   (* forces mode only (--ads-plant mechanics): piston force [N]; slew, winch torque [N.m] *)
    (* twin -> PLC: the state at the start of the cycle the commands are for *)
    fSimTime      : LREAL;                   (* [s] *)
    aJointDeg     : ARRAY [0..2] OF LREAL;   (* boom, jib, slew [deg] *)
    aStroke       : ARRAY [0..3] OF LREAL;   (* cylinders [m]; slew, winch [rad] *)
    aStrokeRate   : ARRAY [0..3] OF LREAL;   (* [m/s]; [rad/s] *)
    aPressureA    : ARRAY [0..3] OF LREAL;   (* [Pa] *)
    aPressureB    : ARRAY [0..3] OF LREAL;   (* [Pa] *)
    fRopeTension  : LREAL;                   (* [N] *)
    aHookPos      : ARRAY [0..2] OF LREAL;   (* hook in the crane vessel's frame [m] *)
    aMru          : ARRAY [0..5] OF LREAL;   (* surge, sway, heave [m]; roll, pitch, yaw [deg] *)
    (* tool point, for a scene with [control]: all five or none *)
    nToolMode      : UDINT;                  (* PLC -> twin: 0 off, 1 hold, 2 compensate *)
    nToolFrame     : UDINT;                  (* PLC -> twin: 0 vessel, 1 world, 2 supply deck, 3 supply heave *)
    aToolTarget    : ARRAY [0..2] OF LREAL;  (* PLC -> twin: target in the frame [m] *)
    aToolTargetVel : ARRAY [0..2] OF LREAL;  (* PLC -> twin: target velocity [m/s] *)
    aToolPoint     : ARRAY [0..2] OF LREAL;  (* twin -> PLC: tool point in the world [m] *)
END_VAR
