"""One arm's side panel: the status, the controls (their visible names are those of
``commands``: "Servo ON", "J1 +", "X -", ...) and the answer of every call.

The panel only shows and forwards: a click becomes a
:class:`~act_interface.tools.view.commands.Command` handed to the arm's
:class:`~act_interface.tools.view.caller.Caller`; nothing is built without a caller (a bag, or
``--read-only``).
"""

from __future__ import annotations

import html
import time

from act_interface.tools.view import commands

__all__ = ['ArmPanel']


class ArmPanel:
    """The GUI of one arm in ``server.gui``.

    :param server: the ``viser.ViserServer``.
    :param title: the folder's title (the namespace).
    :param caller: the arm's caller, or ``None``: no controls.
    :param on_show_arm: called with True / False by the "Show arm" checkbox.
    :param on_clear_trail: called by the "Clear trail" button.
    """

    def __init__(self, server, title: str, caller=None, on_show_arm=None, on_clear_trail=None):
        self.server = server
        self.caller = caller
        gui = server.gui
        self._status_text = self._answers_text = self._stamp_text = None
        self._jog_joints_for = None
        with gui.add_folder(title):
            self.status = gui.add_markdown('waiting for the node ...')
            self.stamp = gui.add_html('<small class="act-view-stamp">joint_states: -</small>')
            # the answers next to the status: what a click did is seen without scrolling
            self.answers = gui.add_markdown('') if caller is not None else None
            self.show_arm = gui.add_checkbox('Show arm', initial_value=True)
            self.clear_trail = gui.add_button('Clear trail')
            if on_show_arm is not None:
                self.show_arm.on_update(lambda _e: on_show_arm(bool(self.show_arm.value)))
            if on_clear_trail is not None:
                self.clear_trail.on_click(lambda _e: on_clear_trail())
            if caller is not None and not caller.read_only:
                self._controls(gui)
            else:
                gui.add_markdown('*read-only: this page commands nothing*')

    # -- building -----------------------------------------------------------------------------

    def _button(self, gui, label: str, make) -> None:
        button = gui.add_button(label)
        button.on_click(lambda _e: self.caller.submit(make()))

    def _controls(self, gui) -> None:
        with gui.add_folder('Controls'):
            for label, operation in commands.SIMPLE_COMMANDS.items():
                if 'gripper' not in label:
                    self._button(gui, label, lambda op=operation, lb=label:
                                 commands.Command(lb, op))
        with gui.add_folder('Speed and gripper'):
            joint = gui.add_slider('Joint speed %', min=0, max=100, step=1, initial_value=20)
            self._button(gui, 'Set joint speed', lambda: commands.speed_joint(joint.value))
            cart = gui.add_slider('Cartesian speed %', min=0, max=100, step=1, initial_value=20)
            self._button(gui, 'Set Cartesian speed',
                         lambda: commands.speed_cartesian(cart.value))
            for label in ('Open gripper', 'Close gripper'):
                self._button(gui, label, lambda lb=label:
                             commands.Command(lb, commands.SIMPLE_COMMANDS[lb]))
            ratio = gui.add_slider('Gripper ratio %', min=0, max=100, step=1, initial_value=50)
            self._button(gui, 'Move gripper', lambda: commands.gripper(ratio.value))
        self.jog = gui.add_folder('Jog')
        with self.jog:
            self.jog_step = gui.add_dropdown('Jog step (mm | deg)', commands.JOG_STEPS,
                                             initial_value=commands.JOG_STEPS[0])
            for axis in commands.CARTESIAN_AXES:
                group = gui.add_button_group(f'{axis} (robot)', (f'{axis} -', f'{axis} +'))
                group.on_click(lambda e, ax=axis: self._jog_cartesian(ax, e.target.value))

    def add_joint_jogs(self, axis_num: int, prismatic: tuple) -> None:
        """The joint jog buttons ("J1 -", "J1 +", ...), once the arm's axes are known."""
        if self.caller is None or self.caller.read_only or self._jog_joints_for is not None:
            return
        self._jog_joints_for = (axis_num, tuple(prismatic))
        with self.jog:
            for i in range(axis_num):
                group = self.server.gui.add_button_group(f'J{i + 1}', (f'J{i + 1} -',
                                                                       f'J{i + 1} +'),
                                                         order=-100 + i)
                group.on_click(lambda e, index=i: self._jog_joint(index, e.target.value))

    # -- clicks -------------------------------------------------------------------------------

    def _step(self) -> float:
        return float(self.jog_step.value)

    def _units(self) -> str:
        return self.caller.facts.units

    def _jog_joint(self, index: int, clicked: str) -> None:
        axis_num, prismatic = self._jog_joints_for
        self.caller.submit(commands.jog_joint(index, axis_num, self._step(),
                                              1 if clicked.endswith('+') else -1,
                                              bool(prismatic[index]) if index < len(prismatic)
                                              else False, self._units()))

    def _jog_cartesian(self, axis: str, clicked: str) -> None:
        self.caller.submit(commands.jog_cartesian(axis, self._step(),
                                                  1 if clicked.endswith('+') else -1,
                                                  self._units()))

    # -- updates (from the page's loop) -------------------------------------------------------

    def set_status(self, text: str) -> None:
        if text != self._status_text:
            self._status_text = text
            self.status.content = text

    def set_stamp(self, stamp_ns: int | None, label: str = 'joint_states') -> None:
        """The stamp of the joint values on screen (s, the node's clock): the bench reads it."""
        text = '-' if stamp_ns is None else f'{stamp_ns / 1e9:.6f}'
        if text != self._stamp_text:
            self._stamp_text = text
            self.stamp.content = (f'<small class="act-view-stamp" data-stamp="{text}">'
                                  f'{html.escape(label)} stamp {text} s</small>')

    def set_answers(self) -> None:
        if self.answers is None:
            return
        lines = [f'{time.strftime("%H:%M:%S", time.localtime(a.wall_time_s))} '
                 f'[{a.button}] {a.text()}' for a in list(self.caller.answers)]
        text = ('**answers** (newest first)  \n' + '  \n'.join(
            line.replace('*', r'\*').replace('_', r'\_') for line in lines)) if lines else ''
        if text != self._answers_text:
            self._answers_text = text
            self.answers.content = text
