(* Holds the boom angle with a PI loop on the main valve, as a TwinCAT user
   writes it: call it once per cycle from MAIN (a 1 ms or 10 ms task), with
   the twin as the plant over ADS (cranetwin run SCENE --control ads
   --ads-route PLC_IP/PLC_NETID:851 [--lockstep]). The same loop in Python
   against pyads' test server: boom_hold.py. *)
FUNCTION_BLOCK FB_BoomHold
VAR_INPUT
    fTargetDeg : LREAL := 20.0;   (* boom angle to hold [deg] *)
    fKp        : LREAL := 0.5;    (* per degree *)
    fTi        : LREAL := 2.0;    (* integral time [s] *)
    fCycle     : LREAL := 0.001;  (* task cycle [s] *)
END_VAR
VAR
    fIntegral  : LREAL;
    fError     : LREAL;
    fCmd       : LREAL;
END_VAR

fError := fTargetDeg - GVL_Twin.aJointDeg[0];
fIntegral := fIntegral + fError * fCycle / fTi;
(* anti-windup: the integral never asks more than the valve can give *)
fIntegral := LIMIT(-1.0 / fKp, fIntegral, 1.0 / fKp);
fCmd := LIMIT(-1.0, fKp * (fError + fIntegral), 1.0);

GVL_Twin.aValveCmd[0] := fCmd;
GVL_Twin.aValveCmd[1] := 0.0;
GVL_Twin.aValveCmd[2] := 0.0;
GVL_Twin.aValveCmd[3] := 0.0;
GVL_Twin.aValveEnable[0] := TRUE;
GVL_Twin.aValveEnable[1] := TRUE;
GVL_Twin.aValveEnable[2] := TRUE;
GVL_Twin.aValveEnable[3] := TRUE;
GVL_Twin.nHeartbeat := GVL_Twin.nHeartbeat + 1;
END_FUNCTION_BLOCK
