MODULE EGM
  ! rapid/EGM.mod — Externally Guided Motion (RobotWare option 689-1) for Periscope's EGM mode.
  !
  ! The robot streams EgmRobot to the sensor (Periscope, UDP device "UCdevice" configured to
  ! the PC's address, port 6511) every 4 ms and follows the EgmSensor pose it gets back: the
  ! camera tool in the base frame. Stops with EGM_STOP_HOLD (never RAMP_DOWN, which returns to
  ! the start point). A lost link (ERR_UDPUC_COMM) holds, waits, and starts again.

  ! --- configuration
  ! The camera's optical centre on the flange (as [mapping] camera_offset_mm / euler in
  ! periscope.toml); mass and load are the Ovrvision bracket's.
  PERS tooldata tCamera := [TRUE, [[0, 0, 50], [0.5, 0.5, 0.5, 0.5]], [0.3, [0, 0, 30], [1, 0, 0, 0], 0, 0, 0]];
  CONST jointtarget home := [[0, 0, 0, 0, -80, -180], [9E9, 9E9, 9E9, 9E9, 9E9, 9E9]];
  CONST num lp_filter_hz := 20;         ! \LpFilter on the corrections
  CONST num max_speed_dev_deg_s := 100; ! \MaxSpeedDeviation, degrees per second per axis
  CONST num cond_time_s := 600;         ! run this long before EGMRunPose returns
  ! \CommTimeout of EGMSetupUC, seconds: no EgmSensor reply this long raises ERR_UDPUC_COMM
  ! and the arm holds (below). Set here rather than left to the controller's default: 0.5 s
  ! is 125 missed 4 ms replies, as the RAPID socket's 500 ms stale-command watchdog.
  CONST num comm_timeout_s := 0.5;
  ! Correction limits around the start pose: x, y, z (mm), rx, ry, rz (degrees).
  CONST egm_minmax lim_x := [-300, 300];
  CONST egm_minmax lim_y := [-300, 300];
  CONST egm_minmax lim_z := [-300, 300];
  CONST egm_minmax lim_rot := [-90, 90];

  VAR egmident egm_id;
  VAR egmstate egm_state;
  CONST pose corr_frame := [[0, 0, 0], [1, 0, 0, 0]];
  CONST pose sens_frame := [[0, 0, 0], [1, 0, 0, 0]];

  PROC main()
    MoveAbsJ home, v400, fine, tool0;
    WHILE TRUE DO
      RunEgm;
    ENDWHILE
  ENDPROC

  PROC RunEgm()
    EGMReset egm_id;
    EGMGetId egm_id;
    egm_state := EGMGetState(egm_id);
    IF egm_state <= EGM_STATE_CONNECTED THEN
      EGMSetupUC ROB_1, egm_id, "default", "UCdevice" \Pose \CommTimeout:=comm_timeout_s;
    ENDIF
    EGMActPose egm_id \Tool:=tCamera \WObj:=wobj0, corr_frame, EGM_FRAME_BASE, sens_frame,
      EGM_FRAME_BASE \x:=lim_x \y:=lim_y \z:=lim_z \rx:=lim_rot \ry:=lim_rot \rz:=lim_rot
      \LpFilter:=lp_filter_hz \SampleRate:=4 \MaxSpeedDeviation:=max_speed_dev_deg_s;
    ! Runs until cond_time_s passes or the link is lost; holds where it is when it ends.
    EGMRunPose egm_id, EGM_STOP_HOLD \x \y \z \Rx \Ry \Rz \CondTime:=cond_time_s
      \RampInTime:=0.05 \PosCorrGain:=1;
    EGMStop egm_id, EGM_STOP_HOLD;
  ERROR
    IF ERRNO = ERR_UDPUC_COMM THEN
      ! No EgmSensor reply within the communication timeout: hold, wait, try again.
      TPWrite "EGM: communication timeout, holding";
      EGMStop egm_id, EGM_STOP_HOLD;
      WaitTime 1;
      TRYNEXT;
    ENDIF
  ENDPROC
ENDMODULE
