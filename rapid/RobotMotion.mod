MODULE RobotMotion
  ! rapid/RobotMotion.mod — the motion task (T_ROB1): MoveL to the newest accepted target.
  !
  ! TCPconnection.mod validates each command and publishes the newest pose in shared_target
  ! (queue-latest: a pose arriving during a move replaces any waiting one). This task moves to
  ! it with MoveL, zone fine and vmax by default (the thesis's best setting, §6.6), stops when
  ! shared_hold is set (watchdog, 'H', link lost), and logs the actual TCP with timestamps:
  ! "time_s x y z q1 q2 q3 q4" per line, the format `periscope analyze` reads.
  ! A second watchdog of its own, on a timer interrupt: when TCPconnection counts no valid
  ! command (shared_valid_count) for stale_ms, it holds, even if that task hangs or dies.

  ! --- configuration
  PERS speeddata move_speed := [7000, 500, 5000, 1000];  ! vmax; e.g. v1000 for a gentler robot
  PERS zonedata move_zone := [TRUE, 0, 0, 0, 0, 0, 0];   ! fine; e.g. z1 to blend
  CONST bool log_enabled := TRUE;
  CONST string log_file := "periscope_tcp.log";
  CONST jointtarget home := [[0, 0, 0, 0, -80, -180], [9E9, 9E9, 9E9, 9E9, 9E9, 9E9]];  ! thesis Setup
  CONST num stale_ms := 500;        ! as TCPconnection.mod's stale_ms
  CONST num watchdog_period_s := 0.05;

  ! --- shared with TCPconnection (same declarations there)
  PERS robtarget shared_target := [[0,0,0],[1,0,0,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  PERS num shared_target_id := 0;
  PERS bool shared_hold := TRUE;
  PERS num shared_state := 0;  ! 0 holding, 1 moving, >= 100 error
  PERS num shared_valid_count := 0;

  VAR num done_id := 0;
  VAR robtarget goal;
  VAR iodev log;
  VAR clock run_clock;
  VAR intnum hold_int;
  VAR intnum watchdog_int;
  VAR num seen_valid_count := 0;
  VAR clock since_valid;

  PROC main()
    Setup;
    WHILE TRUE DO
      IF NOT shared_hold AND shared_target_id <> done_id THEN
        goal := shared_target;  ! copy first: a newer one may arrive during the move
        done_id := shared_target_id;
        shared_state := 1;
        MoveL goal, move_speed, move_zone, tool0 \WObj:=wobj0;
        LogTcp;
      ELSE
        shared_state := 0;
        WaitTime 0.004;
      ENDIF
    ENDWHILE
  ERROR
    ! An unreachable point mid-path or a stopped move: report it and wait for the next command.
    shared_state := 100 + (ERRNO MOD 100);
    StopMoveReset;
    done_id := shared_target_id;
    TRYNEXT;
  ENDPROC

  PROC Setup()
    shared_hold := TRUE;
    shared_state := 0;
    ConfJ \Off;
    ConfL \Off;
    MoveAbsJ home, v400, fine, tool0;
    done_id := shared_target_id;
    ClkReset run_clock;
    ClkStart run_clock;
    IF log_enabled Open "HOME:" \File:=log_file, log \Write;
    ! The watchdog: when TCPconnection sets shared_hold, stop the current MoveL at once.
    IDelete hold_int;
    CONNECT hold_int WITH HoldTrap;
    IPers shared_hold, hold_int;
    ! Its own watchdog: valid commands counted by TCPconnection, checked every 50 ms.
    seen_valid_count := shared_valid_count;
    ClkReset since_valid;
    ClkStart since_valid;
    IDelete watchdog_int;
    CONNECT watchdog_int WITH WatchdogTrap;
    ITimer watchdog_period_s, watchdog_int;
  ENDPROC

  TRAP WatchdogTrap
    IF shared_valid_count <> seen_valid_count THEN
      seen_valid_count := shared_valid_count;
      ClkReset since_valid;
      ClkStart since_valid;
    ELSEIF ClkRead(since_valid) * 1000 > stale_ms AND NOT shared_hold THEN
      shared_hold := TRUE;  ! HoldTrap stops the move
    ENDIF
  ENDTRAP

  TRAP HoldTrap
    IF shared_hold THEN
      StopMove;
      ClearPath;
      StartMove;
      shared_state := 0;
      done_id := shared_target_id;
    ENDIF
  ENDTRAP

  PROC LogTcp()
    VAR robtarget p;
    IF NOT log_enabled RETURN;
    p := CRobT(\Tool:=tool0 \WObj:=wobj0);
    Write log, "" \Num:=ClkRead(run_clock \HighRes) \NoNewLine;
    Write log, " " \Num:=p.trans.x \NoNewLine;
    Write log, " " \Num:=p.trans.y \NoNewLine;
    Write log, " " \Num:=p.trans.z \NoNewLine;
    Write log, " " \Num:=p.rot.q1 \NoNewLine;
    Write log, " " \Num:=p.rot.q2 \NoNewLine;
    Write log, " " \Num:=p.rot.q3 \NoNewLine;
    Write log, " " \Num:=p.rot.q4;
  ENDPROC
ENDMODULE
