"""A fake pigpio daemon on loopback, for testing the real ``pigpio`` client.

It speaks pigpiod's socket protocol: 16-byte commands ``(cmd, p1, p2, p3)``
(native uint32; ``p3`` bytes of extension follow), 16-byte replies
``(cmd, p1, p2, result)``; ``NOIB`` turns a connection into a notification
stream of 12-byte reports ``(seqno u16, flags u16, tick u32, levels u32)``,
``flags`` 0 for a level change, ``0x20 | gpio`` for a watchdog timeout.

It implements the commands the client sends for hll's drivers: MODES 0,
READ 3, WRITE 4, SERVO 8, WDOG 9, BR1 10, TICK 16, HWVER 17, NB 19, NC 21,
TRIG 37 (4-byte extension: level), NOIB 99; anything else is logged and
answered PI_UNKNOWN_COMMAND (-88).

The simulated HC-SR04 (TRIG on ``trigger_gpio``, ECHO on ``echo_gpio``)
answers a trigger of at least 10 µs by raising ECHO ``ECHO_DELAY_US`` after
the trigger ends and lowering it ``width`` µs later, ticks computed exactly
from the trigger's tick and reported when the time has come.  The width
comes from ``echo``: a callable ``echo(daemon) -> width`` or an iterable
(a script) of widths, consumed one per trigger, where a width is µs, or one
of ``NO_ECHO`` (ECHO never rises), ``STUCK_HIGH`` (rises, never falls) or
``NO_OBJECT`` (the HC-SR04's 38 ms pulse when nothing answers).
:func:`distances` turns ranges in metres into widths.

Faults: ``set_tick`` / ``next_tick_reply`` / ``next_trigger_tick`` place the
tick counter (for the 2³² wraparound), ``vanish_after_triggers`` drops every
connection and the listener at the n-th trigger (the daemon dying), and
``stop`` ends it cleanly.  Use it as a context manager; ``port`` is an
ephemeral port on 127.0.0.1 to pass to ``pigpio.pi("127.0.0.1", port)``.
"""

from __future__ import annotations

import heapq
import itertools
import socket
import struct
import threading
import time
from typing import Any, Callable, Dict, Iterable, Iterator, List, Optional, Tuple, Union

# fmt: off
MODES, READ, WRITE, SERVO, WDOG, BR1, TICK, HWVER, NB, NC, TRIG, NOIB = (
    0, 3, 4, 8, 9, 10, 16, 17, 19, 21, 37, 99)
CMD_NAMES = {0: "MODES", 3: "READ", 4: "WRITE", 8: "SERVO", 9: "WDOG", 10: "BR1", 16: "TICK",
             17: "HWVER", 19: "NB", 21: "NC", 37: "TRIG", 99: "NOIB"}
# fmt: on
PI_BAD_USER_GPIO, PI_BAD_GPIO, PI_BAD_MODE, PI_BAD_LEVEL = -2, -3, -4, -5
PI_BAD_PULSEWIDTH, PI_BAD_WDOG_TIMEOUT, PI_BAD_HANDLE, PI_BAD_PULSELEN = -7, -15, -25, -46
PI_UNKNOWN_COMMAND = -88
NTFY_FLAGS_WDOG = 1 << 5

NO_ECHO = "no-echo"
STUCK_HIGH = "stuck-high"
NO_OBJECT = "no-object"
NO_OBJECT_US = 38000.0
ECHO_DELAY_US = 450  # HC-SR04: trigger end → echo rise (the 8-cycle burst, ~0.45 ms)
HWREV = 0xA02082  # a Pi 3 Model B

Width = Union[float, str]


def distances(ranges_m: Iterable[Optional[float]], temperature_c: float = 20.0) -> Iterator[Width]:
    """Echo widths (µs) of ranges (m) at ``temperature_c``; None → NO_OBJECT."""
    c = 331.3 + 0.606 * temperature_c
    for r in ranges_m:
        yield NO_OBJECT if r is None else 2.0 * r / c * 1e6


class _Conn:
    def __init__(self, sock: socket.socket) -> None:
        self.sock = sock
        self.lock = threading.Lock()
        self.handle: Optional[int] = None  # notification handle once NOIB
        self.bits = 0
        self.seq = 0


class FakePigpiod:
    """The fake daemon; see the module docstring.

    Parameters
    ----------
    echo : callable or iterable, optional
        Echo widths (see module docstring).  Default: always ``NO_ECHO``.
    trigger_gpio, echo_gpio : int
        The simulated HC-SR04's pins.
    tick0 : int
        Tick at start.
    """

    def __init__(
        self,
        echo: Union[Callable[[FakePigpiod], Width], Iterable[Width], None] = None,
        *,
        trigger_gpio: int = 23,
        echo_gpio: int = 24,
        tick0: int = 1_000_000,
    ) -> None:
        self.trigger_gpio = trigger_gpio
        self.echo_gpio = echo_gpio
        self._echo_fn: Optional[Callable[[FakePigpiod], Width]] = None
        self._echo_it: Optional[Iterator[Width]] = None
        self.set_echo(echo)
        self._lock = threading.RLock()
        self._t0 = time.monotonic()
        self._tick0 = tick0
        self.levels = 0
        self.modes: Dict[int, int] = {}
        self.servo: Dict[int, int] = {}
        self.servo_log: List[Tuple[float, int, int]] = []  # (monotonic, gpio, pulse µs)
        self.commands: List[Tuple[str, int, int]] = []
        self.echoes: List[Tuple[int, int]] = []  # (rise tick, fall tick) emitted
        self.triggers = 0
        self.trigger_times: List[float] = []  # monotonic time of each TRIG
        self.next_tick_reply: Optional[int] = None
        self.next_trigger_tick: Optional[int] = None
        self.vanish_after_triggers: Optional[int] = None
        self.vanish_replies = True  # reply to the fatal TRIG before vanishing?
        self._wdog: Dict[int, int] = {}  # gpio -> ms
        self._wdog_gen: Dict[int, int] = {}
        self._conns: List[_Conn] = []
        self._handles = itertools.count(0)
        self._events: List[Tuple[float, int, Callable[[], None]]] = []
        self._ev_seq = itertools.count()
        self._ev_cond = threading.Condition(self._lock)
        self._running = True
        self._threads: List[threading.Thread] = []
        self._srv = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self._srv.bind(("127.0.0.1", 0))
        self._srv.listen(8)
        self._srv.settimeout(0.05)
        self.host, self.port = self._srv.getsockname()
        self._spawn(self._accept_loop, "fake-pigpiod-accept")
        self._spawn(self._event_loop, "fake-pigpiod-events")

    # -- configuration ---------------------------------------------------------------

    def set_echo(self, echo: Any) -> None:
        """Replace the echo source (callable, script, or None for NO_ECHO)."""
        if echo is None:
            self._echo_fn, self._echo_it = (lambda d: NO_ECHO), None
        elif callable(echo):
            self._echo_fn, self._echo_it = echo, None
        else:
            self._echo_fn, self._echo_it = None, iter(echo)

    def tick(self) -> int:
        """The current tick (µs, mod 2³²)."""
        with self._lock:
            return (self._tick0 + int((time.monotonic() - self._t0) * 1e6)) & 0xFFFFFFFF

    def set_tick(self, value: int) -> None:
        """Make the tick counter read ``value`` now."""
        with self._lock:
            self._t0 = time.monotonic()
            self._tick0 = value & 0xFFFFFFFF

    def servo_pulsewidth(self, gpio: int) -> int:
        """The servo pulse (µs) last set on ``gpio`` (0: off)."""
        with self._lock:
            return self.servo.get(gpio, 0)

    def notification_count(self) -> int:
        """Open notification streams."""
        with self._lock:
            return sum(1 for c in self._conns if c.handle is not None)

    # -- lifetime --------------------------------------------------------------------

    def _spawn(self, fn: Callable[..., None], name: str, *args: Any) -> None:
        t = threading.Thread(target=fn, args=args, name=name, daemon=True)
        self._threads.append(t)
        t.start()

    def vanish(self) -> None:
        """Die abruptly: close the listener and every connection."""
        with self._lock:
            self._running = False
            conns, self._conns = list(self._conns), []
            self._ev_cond.notify_all()
        for c in conns:
            try:
                c.sock.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            c.sock.close()
        try:
            self._srv.close()
        except OSError:
            pass

    def stop(self) -> None:
        """Stop and join every thread (idempotent)."""
        self.vanish()
        for t in self._threads:
            if t is not threading.current_thread():
                t.join(2.0)

    def __enter__(self) -> FakePigpiod:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.stop()

    # -- sockets ---------------------------------------------------------------------

    def _accept_loop(self) -> None:
        while self._running:
            try:
                sock, _ = self._srv.accept()
            except socket.timeout:
                continue
            except OSError:
                return
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            c = _Conn(sock)
            with self._lock:
                if not self._running:
                    sock.close()
                    return
                self._conns.append(c)
            self._spawn(self._serve, "fake-pigpiod-conn", c)

    def _recv_exact(self, c: _Conn, n: int) -> Optional[bytes]:
        buf = b""
        while len(buf) < n:
            try:
                chunk = c.sock.recv(n - len(buf))
            except OSError:
                return None
            if not chunk:
                return None
            buf += chunk
        return buf

    def _serve(self, c: _Conn) -> None:
        try:
            while self._running:
                head = self._recv_exact(c, 16)
                if head is None:
                    break
                cmd, p1, p2, p3 = struct.unpack("IIII", head)
                ext = self._recv_exact(c, p3) if p3 else b""
                if ext is None:
                    break
                if cmd == NC and c.handle is not None and p1 == c.handle:
                    # the client's stop(): pigpiod ends the stream and answers;
                    # the client then closes the socket
                    with self._lock:
                        c.handle = None
                    with c.lock:
                        c.sock.sendall(struct.pack("IIII", cmd, p1, p2, 0))
                    continue
                res = self._command(c, cmd, p1, p2, ext)
                if res is None:  # vanished
                    return
                with c.lock:
                    c.sock.sendall(struct.pack("IIII", cmd, p1, p2, res & 0xFFFFFFFF))
        except OSError:
            pass
        finally:
            with self._lock:
                if c in self._conns:
                    self._conns.remove(c)
            try:
                c.sock.close()
            except OSError:
                pass

    def _command(self, c: _Conn, cmd: int, p1: int, p2: int, ext: bytes) -> Optional[int]:
        with self._lock:
            self.commands.append((CMD_NAMES.get(cmd, str(cmd)), p1, p2))
            if cmd == MODES:
                if p1 > 53:
                    return PI_BAD_GPIO
                if p2 > 7:
                    return PI_BAD_MODE
                self.modes[p1] = p2
                return 0
            if cmd == READ:
                return PI_BAD_GPIO if p1 > 53 else (self.levels >> p1) & 1
            if cmd == WRITE:
                if p1 > 53:
                    return PI_BAD_GPIO
                if p2 > 1:
                    return PI_BAD_LEVEL
                self._set_level(p1, p2, self.tick())
                return 0
            if cmd == SERVO:
                if p1 > 31:
                    return PI_BAD_USER_GPIO
                if p2 != 0 and not 500 <= p2 <= 2500:
                    return PI_BAD_PULSEWIDTH
                self.servo[p1] = p2
                self.servo_log.append((time.monotonic(), p1, p2))
                return 0
            if cmd == WDOG:
                if p1 > 31:
                    return PI_BAD_USER_GPIO
                if p2 > 60000:
                    return PI_BAD_WDOG_TIMEOUT
                self._wdog[p1] = p2
                self._arm_watchdog(p1)
                return 0
            if cmd == BR1:
                return self.levels & 0xFFFFFFFF
            if cmd == TICK:
                if self.next_tick_reply is not None:
                    reply = self.next_tick_reply & 0xFFFFFFFF
                    self.set_tick(reply)
                    self.next_tick_reply = None
                    return reply
                return self.tick()
            if cmd == HWVER:
                return HWREV
            if cmd == NOIB:
                c.handle = next(self._handles)
                c.bits = 0
                return c.handle
            if cmd == NB:
                for other in self._conns:
                    if other.handle == p1:
                        other.bits = p2
                        return 0
                return PI_BAD_HANDLE
            if cmd == NC:  # on the command socket
                for other in self._conns:
                    if other.handle == p1:
                        other.handle = None
                        return 0
                return PI_BAD_HANDLE
            if cmd == TRIG:
                level = struct.unpack("I", ext[:4])[0] if len(ext) >= 4 else 1
                if p1 > 31:
                    return PI_BAD_USER_GPIO
                if not 1 <= p2 <= 100:
                    return PI_BAD_PULSELEN
                if level > 1:
                    return PI_BAD_LEVEL
                self.triggers += 1
                self.trigger_times.append(time.monotonic())
                if (
                    self.vanish_after_triggers is not None
                    and self.triggers >= self.vanish_after_triggers
                ):
                    if not self.vanish_replies:
                        self._spawn(self.vanish, "fake-pigpiod-vanish")
                        return None
                    self._schedule(0.0005, self.vanish)
                    return 0
                self._trigger(p1, p2, level)
                return 0
            return PI_UNKNOWN_COMMAND

    # -- GPIO model ------------------------------------------------------------------

    def _trigger(self, gpio: int, pulse_us: int, level: int) -> None:
        if self.next_trigger_tick is not None:
            # the trigger's tick is exactly the one asked for: reading the clock after
            # set_tick let a descheduled thread move it by milliseconds (seen in CI)
            t = self.next_trigger_tick & 0xFFFFFFFF
            self.set_tick(t)
            self.next_trigger_tick = None
        else:
            t = self.tick()
        self._set_level(gpio, level, t)
        self._schedule(
            pulse_us * 1e-6, lambda: self._set_level(gpio, 1 - level, (t + pulse_us) & 0xFFFFFFFF)
        )
        if gpio != self.trigger_gpio or level != 1 or pulse_us < 10:
            return
        if (self.levels >> self.echo_gpio) & 1:
            return  # the module is still busy (ECHO high): it ignores the trigger
        width = self._next_width()
        if width == NO_ECHO:
            return
        rise_dt = pulse_us + ECHO_DELAY_US
        rise = (t + rise_dt) & 0xFFFFFFFF
        self._schedule(rise_dt * 1e-6, lambda: self._set_level(self.echo_gpio, 1, rise))
        if width == STUCK_HIGH:
            return
        w = NO_OBJECT_US if width == NO_OBJECT else float(width)
        fall_dt = rise_dt + int(round(w))
        fall = (t + fall_dt) & 0xFFFFFFFF
        self.echoes.append((rise, fall))
        self._schedule(fall_dt * 1e-6, lambda: self._set_level(self.echo_gpio, 0, fall))

    def _next_width(self) -> Width:
        if self._echo_fn is not None:
            return self._echo_fn(self)
        try:
            return next(self._echo_it)  # type: ignore[arg-type]
        except StopIteration:
            return NO_ECHO

    def _set_level(self, gpio: int, level: int, tick: int) -> None:
        with self._lock:
            old = self.levels
            if level:
                self.levels |= 1 << gpio
            else:
                self.levels &= ~(1 << gpio)
            if self.levels == old:
                return
            self._report(1 << gpio, 0, tick)
            if self._wdog.get(gpio):
                self._arm_watchdog(gpio)

    def _report(self, bit: int, flags: int, tick: int) -> None:
        for c in list(self._conns):
            if c.handle is None or not c.bits & bit:
                continue
            msg = struct.pack(
                "HHII", c.seq & 0xFFFF, flags, tick & 0xFFFFFFFF, self.levels & 0xFFFFFFFF
            )
            c.seq += 1
            try:
                with c.lock:
                    c.sock.sendall(msg)
            except OSError:
                pass

    def _arm_watchdog(self, gpio: int) -> None:
        gen = self._wdog_gen.get(gpio, 0) + 1
        self._wdog_gen[gpio] = gen
        ms = self._wdog.get(gpio, 0)
        if ms:
            self._schedule(ms / 1000.0, lambda: self._watchdog_fire(gpio, gen))

    def _watchdog_fire(self, gpio: int, gen: int) -> None:
        with self._lock:
            if self._wdog_gen.get(gpio) != gen or not self._wdog.get(gpio):
                return
            self._report(1 << gpio, NTFY_FLAGS_WDOG | gpio, self.tick())
            self._arm_watchdog(gpio)  # pigpio repeats every timeout while quiet

    # -- scheduler -------------------------------------------------------------------

    def _schedule(self, delay_s: float, fn: Callable[[], None]) -> None:
        with self._lock:
            heapq.heappush(self._events, (time.monotonic() + delay_s, next(self._ev_seq), fn))
            self._ev_cond.notify_all()

    def _event_loop(self) -> None:
        with self._ev_cond:
            while self._running:
                if not self._events:
                    self._ev_cond.wait(0.1)
                    continue
                due, _, fn = self._events[0]
                now = time.monotonic()
                if due > now:
                    self._ev_cond.wait(min(due - now, 0.1))
                    continue
                heapq.heappop(self._events)
                fn()
