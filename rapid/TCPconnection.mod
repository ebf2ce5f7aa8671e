MODULE TCPconnection
  ! rapid/TCPconnection.mod — the RAPID-socket server task (second, non-motion task).
  !
  ! Protocol: docs/protocol.md. One line per command, at most 80 characters:
  !   P,<seq>,<x>,<y>,<z>,<q1>,<q2>,<q3>,<q4>,<sum>\0A     H,<seq>,<sum>\0A
  ! Every message is validated (length, terminator, separators, numbers, checksum, finite,
  ! quaternion norm, workspace, reachable) and answered:
  !   A,<seq>,<state>,<x>,<y>,<z>,<q1>,<q2>,<q3>,<q4>,<sum>   or   R,<seq>,<reason>,<sum>
  ! The ack carries the arm's tool0 pose in wobj0 as CRobT reads it when acking (the PC's
  ! camera pose at capture, for reprojection); at most 77 characters with the newline.
  ! A bad message is rejected, never fatal. The newest accepted pose
  ! goes to RobotMotion through the shared PERS variables (queue-latest). A watchdog asks
  ! RobotMotion to stop when no valid command came for stale_ms, or the client disconnected;
  ! it is checked on every loop iteration, and only a valid command resets it (a connect,
  ! garbage or a rejected line never does).
  !
  ! Sessions (docs/protocol.md "Sessions"): one client at a time, and only allowed_client.
  ! Another connection gets one line, R,0,busy or R,0,client, and is closed, counted and
  ! logged with its address. A newcomer replaces the session only once the session sent no
  ! valid command for stale_ms (the watchdog has held the arm). Within a session seq must
  ! increase: an older or repeated seq is answered R,<seq>,duplicate and never applied.

  ! --- configuration
  CONST string bind_ip := "192.168.125.1";  ! the controller's service port; "127.0.0.1" in RobotStudio
  CONST num bind_port := 1025;
  CONST string allowed_client := "192.168.125.2";  ! the Periscope PC; "127.0.0.1" in RobotStudio
  CONST num stale_ms := 500;                 ! no valid command this long: stop motion
  CONST num rx_timeout_s := 0.05;            ! each receive waits at most this: the loop's period
  CONST num accept_poll_s := 0.01;           ! how long each loop looks for a second client
  CONST num max_abs_mm := 9999.9;
  CONST num quat_tol := 0.001;
  ! Workspace box for tool0 in wobj0, mm (as robot.workspace_min_mm / _max_mm).
  CONST pos ws_min := [-810, -810, -200];
  CONST pos ws_max := [810, 810, 1200];

  ! --- shared with RobotMotion (same declarations there)
  PERS robtarget shared_target := [[0,0,0],[1,0,0,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  PERS num shared_target_id := 0;   ! incremented per accepted pose
  PERS bool shared_hold := TRUE;    ! TRUE: RobotMotion stops and waits
  PERS num shared_state := 0;       ! 0 holding, 1 moving, >= 100 error (set by RobotMotion)
  PERS num shared_valid_count := 0; ! incremented per valid command (RobotMotion's watchdog)

  VAR socketdev server_socket;
  ! Two client sockets: the session's and a newcomer's. A socketdev cannot be assigned, so
  ! `current` names which one holds the session, and a newcomer that replaces it swaps them.
  VAR socketdev client_a;
  VAR socketdev client_b;
  VAR num current := 1;
  VAR bool handed_over := FALSE;  ! the newcomer socket is already accepted: serve it
  VAR string client_ip;
  VAR string newcomer_ip;
  VAR string rx;
  VAR string reason;
  VAR num seq;
  VAR num last_seq := 0;
  VAR bool has_seq := FALSE;
  VAR num values{7};
  VAR clock since_command;
  VAR bool connected := FALSE;
  VAR num refused := 0;  ! connections refused (busy or client) since the task started

  PROC main()
    SocketCreate server_socket;
    SocketBind server_socket, bind_ip, bind_port;
    SocketListen server_socket;
    shared_hold := TRUE;
    WHILE TRUE DO
      IF current = 1 THEN
        Session client_a, client_b;
      ELSE
        Session client_b, client_a;
      ENDIF
    ENDWHILE
  ENDPROC

  ! One session on `sock` (accepted here, or handed over already accepted), serving until the
  ! client goes or a newcomer replaces it; `spare` takes the newcomers meanwhile.
  PROC Session(VAR socketdev sock, VAR socketdev spare)
    IF NOT handed_over THEN
      AcceptAllowed sock;
    ENDIF
    handed_over := FALSE;
    connected := TRUE;
    has_seq := FALSE;
    ClkReset since_command;
    ClkStart since_command;
    TPWrite "TCPconnection: session from " + client_ip;
    WHILE connected DO
      ServeOne sock;
      Watchdog;
      IF connected CheckNewcomer sock, spare;
    ENDWHILE
    shared_hold := TRUE;  ! link gone: hold
    SocketClose sock;
  ERROR
    IF ERRNO = ERR_SOCK_CLOSED THEN
      shared_hold := TRUE;
      SocketClose sock;
      handed_over := FALSE;
      RETURN;
    ENDIF
  ENDPROC

  ! Waits for a connection from allowed_client; any other address is refused and closed.
  PROC AcceptAllowed(VAR socketdev sock)
    WHILE TRUE DO
      SocketAccept server_socket, sock \ClientAddress:=client_ip \Time:=WAIT_MAX;
      IF client_ip = allowed_client RETURN;
      Refuse sock, client_ip, "client";
    ENDWHILE
  ENDPROC

  ! A second client while the session runs: refused while the session commands the arm; once
  ! the watchdog has held it (no valid command for stale_ms), the newcomer replaces it.
  PROC CheckNewcomer(VAR socketdev sock, VAR socketdev spare)
    SocketAccept server_socket, spare \ClientAddress:=newcomer_ip \Time:=accept_poll_s;
    IF newcomer_ip <> allowed_client THEN
      Refuse spare, newcomer_ip, "client";
    ELSEIF ClkRead(since_command) * 1000 <= stale_ms THEN
      Refuse spare, newcomer_ip, "busy";
    ELSE
      TPWrite "TCPconnection: session from " + client_ip + " replaced by " + newcomer_ip;
      shared_hold := TRUE;
      SocketClose sock;
      client_ip := newcomer_ip;
      current := 3 - current;  ! the spare socket now holds the session
      handed_over := TRUE;
      connected := FALSE;
    ENDIF
  ERROR
    IF ERRNO = ERR_SOCK_TIMEOUT THEN
      RETURN;  ! nobody waiting
    ELSEIF ERRNO = ERR_SOCK_CLOSED THEN
      SocketClose spare;
      RETURN;
    ENDIF
  ENDPROC

  ! One line, R,0,<why>, then closed; counted, and logged with the address (the first ten,
  ! then every hundredth, so a connect flood does not flood the event log).
  PROC Refuse(VAR socketdev sock, string ip, string why)
    VAR string body;
    body := "R,0," + why + ",";
    refused := refused + 1;
    IF refused <= 10 OR refused MOD 100 = 0 THEN
      TPWrite "TCPconnection: refused " + ip + " (" + why + "), " + NumToStr(refused, 0) + " so far";
    ENDIF
    SocketSend sock \Str:=body + Checksum(body) + "\0A";
    SocketClose sock;
  ERROR
    IF ERRNO = ERR_SOCK_CLOSED THEN
      SocketClose sock;
      RETURN;
    ENDIF
  ENDPROC

  ! The stale-command watchdog, on every loop iteration whatever arrived: only a valid
  ! command (ServeOne) restarts since_command.
  PROC Watchdog()
    IF ClkRead(since_command) * 1000 > stale_ms AND NOT shared_hold THEN
      shared_hold := TRUE;
    ENDIF
  ENDPROC

  ! Receives one message (with a short timeout so the loop keeps running) and answers it.
  PROC ServeOne(VAR socketdev sock)
    VAR bool ok;
    rx := "";
    SocketReceive sock \Str:=rx \Time:=rx_timeout_s;
    ok := Validate(rx);
    IF ok THEN
      ClkReset since_command;
      ClkStart since_command;
      last_seq := seq;
      has_seq := TRUE;
      Reply sock, "A," + NumToStr(seq, 0) + "," + NumToStr(shared_state, 0) + "," + PoseFields();
    ELSE
      Reply sock, "R," + NumToStr(seq, 0) + "," + reason + ",";
    ENDIF
  ERROR
    IF ERRNO = ERR_SOCK_TIMEOUT THEN
      RETURN;  ! no message: the caller's Watchdog runs next
    ELSEIF ERRNO = ERR_SOCK_CLOSED THEN
      connected := FALSE;
      RETURN;
    ENDIF
  ENDPROC

  ! Within a session seq must increase, modulo 1000000 (the wire's range): ahead by less than
  ! half the range is newer, so 999999 -> 0 is the next one.
  FUNC bool SeqIsNewer(num s, num last)
    VAR num ahead;
    ahead := (s - last + 1000000) MOD 1000000;
    RETURN ahead > 0 AND ahead < 500000;
  ENDFUNC

  ! The arm's pose now, as the ack's seven fields (x,y,z mm to 0.1; q1..q4 to 1e-5), each
  ! followed by ','. CRobT in this non-motion task names the motion task whose robot it reads.
  FUNC string PoseFields()
    VAR robtarget measured;
    measured := CRobT(\TaskName:="T_ROB1" \Tool:=tool0 \WObj:=wobj0);
    RETURN NumToStr(measured.trans.x, 1) + "," + NumToStr(measured.trans.y, 1) + ","
      + NumToStr(measured.trans.z, 1) + "," + NumToStr(measured.rot.q1, 5) + ","
      + NumToStr(measured.rot.q2, 5) + "," + NumToStr(measured.rot.q3, 5) + ","
      + NumToStr(measured.rot.q4, 5) + ",";
  ENDFUNC

  PROC Reply(VAR socketdev sock, string body)
    SocketSend sock \Str:=body + Checksum(body) + "\0A";
  ENDPROC

  ! Sum of character codes modulo 256, three digits.
  FUNC string Checksum(string s)
    VAR num sum := 0;
    VAR string digits;
    FOR i FROM 1 TO StrLen(s) DO
      sum := sum + StrToByte(StrPart(s, i, 1) \Char);
    ENDFOR
    sum := sum MOD 256;
    digits := NumToStr(sum, 0);
    WHILE StrLen(digits) < 3 DO
      digits := "0" + digits;
    ENDWHILE
    RETURN digits;
  ENDFUNC

  ! Checks one message; on success for a pose, publishes it; sets `reason` otherwise.
  FUNC bool Validate(string msg)
    VAR num len;
    VAR num last_comma := 0;
    VAR num start;
    VAR num comma;
    VAR num nfields := 0;
    VAR string field;
    VAR string body;
    VAR num given;
    VAR num norm;
    VAR robtarget t;
    VAR jointtarget j;
    seq := 0;
    len := StrLen(msg);
    IF len = 0 THEN
      reason := "empty";
      RETURN FALSE;
    ENDIF
    IF len > 80 THEN
      reason := "toolong";
      RETURN FALSE;
    ENDIF
    IF StrPart(msg, len, 1) <> "\0A" THEN
      reason := "truncated";
      RETURN FALSE;
    ENDIF
    ! Find the last ',' (the checksum follows it).
    FOR i FROM 1 TO len - 1 DO
      IF StrPart(msg, i, 1) = "," last_comma := i;
    ENDFOR
    IF last_comma = 0 THEN
      reason := "fields";
      RETURN FALSE;
    ENDIF
    body := StrPart(msg, 1, last_comma);
    IF len - 1 - last_comma <> 3 OR NOT StrToVal(StrPart(msg, last_comma + 1, 3), given) THEN
      reason := "number";
      RETURN FALSE;
    ENDIF
    IF Checksum(body) <> StrPart(msg, last_comma + 1, 3) THEN
      reason := "checksum";
      RETURN FALSE;
    ENDIF
    ! Split the fields before the checksum.
    start := 3;
    IF StrPart(body, 2, 1) <> "," THEN
      reason := "type";
      RETURN FALSE;
    ENDIF
    WHILE start <= last_comma DO
      comma := StrFind(body, start, ",");
      field := StrPart(body, start, comma - start);
      nfields := nfields + 1;
      IF nfields > 8 THEN
        reason := "fields";
        RETURN FALSE;
      ENDIF
      IF nfields = 1 THEN
        IF NOT StrToVal(field, seq) THEN
          reason := "number";
          RETURN FALSE;
        ENDIF
        IF seq < 0 OR seq > 999999 OR Trunc(seq) <> seq THEN
          reason := "range";
          RETURN FALSE;
        ENDIF
      ELSE
        ! StrToVal rejects "nan"/"inf", so non-finite values fail here as numbers.
        IF NOT StrToVal(field, values{nfields - 1}) THEN
          reason := "number";
          RETURN FALSE;
        ENDIF
      ENDIF
      start := comma + 1;
    ENDWHILE
    ! Never applied twice: checked before the hold or the pose below takes effect.
    IF has_seq AND NOT SeqIsNewer(seq, last_seq) THEN
      reason := "duplicate";
      RETURN FALSE;
    ENDIF
    IF StrPart(body, 1, 1) = "H" THEN
      IF nfields <> 1 THEN
        reason := "fields";
        RETURN FALSE;
      ENDIF
      shared_valid_count := shared_valid_count + 1;
      shared_hold := TRUE;
      RETURN TRUE;
    ENDIF
    IF StrPart(body, 1, 1) <> "P" THEN
      reason := "type";
      RETURN FALSE;
    ENDIF
    IF nfields <> 8 THEN
      reason := "fields";
      RETURN FALSE;
    ENDIF
    FOR i FROM 1 TO 3 DO
      IF Abs(values{i}) > max_abs_mm THEN
        reason := "range";
        RETURN FALSE;
      ENDIF
    ENDFOR
    norm := Sqrt(values{4}*values{4} + values{5}*values{5} + values{6}*values{6} + values{7}*values{7});
    IF Abs(norm - 1) > quat_tol THEN
      reason := "quatnorm";
      RETURN FALSE;
    ENDIF
    IF values{1} < ws_min.x OR values{1} > ws_max.x OR values{2} < ws_min.y OR values{2} > ws_max.y
        OR values{3} < ws_min.z OR values{3} > ws_max.z THEN
      reason := "workspace";
      RETURN FALSE;
    ENDIF
    t := CRobT(\TaskName:="T_ROB1" \Tool:=tool0 \WObj:=wobj0);
    t.trans := [values{1}, values{2}, values{3}];
    t.rot := NOrient([values{4}, values{5}, values{6}, values{7}]);
    IF NOT IsReachable(t) THEN
      reason := "unreachable";
      RETURN FALSE;
    ENDIF
    shared_target := t;
    shared_target_id := shared_target_id + 1;
    ! The count before the hold is lifted, so RobotMotion's watchdog never sees a fresh
    ! command with an old count.
    shared_valid_count := shared_valid_count + 1;
    shared_hold := FALSE;
    RETURN TRUE;
  ENDFUNC

  ! CalcJointT raises ERR_ROBLIMIT (or ERR_OUTSIDE_REACH) for a pose the arm cannot take.
  FUNC bool IsReachable(robtarget t)
    VAR jointtarget j;
    j := CalcJointT(t, tool0 \WObj:=wobj0);
    RETURN TRUE;
  ERROR
    IF ERRNO = ERR_ROBLIMIT OR ERRNO = ERR_OUTSIDE_REACH THEN
      SkipWarn;
      RETURN FALSE;
    ENDIF
  ENDFUNC
ENDMODULE
