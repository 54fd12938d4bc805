"""The transition function of help-supporting ALLIANCE (spec/model.md).

One tick is one transition. ``step(scenario, state, choice)`` is the whole semantics: the
environment's ``choice`` (faults, search outcomes, message deliveries and losses) is applied,
then every live robot updates deterministically from its own state and the messages it received
(equation (1) and the handshake automaton), then the world moves the boxes and the robots sense
the outcome. ``choices`` lists every choice the environment has in a state, in a fixed order;
``successors`` pairs each with its next state. The simulator, the explorer and the oracle all
drive these functions; nothing else in the project knows a rule of the model.

The modules, in the order a tick reads them:

- ``state``: what a state is (messages, copies, robot records, the world), the slots, and the
  state at tick 0;
- ``rules``: the rules in force, one switch per rule of the paper, and the mutants;
- ``environment``: what the environment may choose, and in which order;
- ``tick``: one tick (``step``, ``successors``);
- ``world``: faults, the channel, the push, sensing, new copies;
- ``robot``: one robot's update, step 3a to 3g;
- ``motivation``: equation (1), one function per factor, each with its reason.
"""

from .environment import choices, iter_choices, options
from .motivation import (
    Acquiescence,
    ActivitySuppression,
    Factors,
    HelpRequest,
    Impatience,
    ImpatienceReset,
    Reasons,
    SensoryFeedback,
)
from .rules import MODEL, MUTANTS, VARIANTS, Mutant, Rules, Variant, rules_of
from .state import (
    ACCEPT,
    DECLARE,
    DONE,
    IDLE,
    JOINTLY,
    MESSAGE_KINDS,
    NONE,
    P_H_JOINT,
    P_H_READY,
    P_H_SEARCH,
    P_IDLE,
    P_JOINT,
    P_PAIRED,
    P_PUSH,
    P_SEARCH,
    P_TRY,
    P_WAIT,
    PHASES,
    PREPARED,
    PUSHING_PHASES,
    READY,
    REQUEST,
    REQUESTER_PHASES,
    SEARCH_PHASES,
    START,
    Choice,
    Copy,
    Message,
    Options,
    RobotState,
    State,
    blank_robot,
    clock_cap,
    help_slot,
    initial,
    is_terminal,
    search_window,
    slot_name,
    slot_task,
)
from .tick import Memo, step, successors

__all__ = [
    "ACCEPT",
    "DECLARE",
    "DONE",
    "IDLE",
    "JOINTLY",
    "MESSAGE_KINDS",
    "MODEL",
    "MUTANTS",
    "NONE",
    "PHASES",
    "PREPARED",
    "PUSHING_PHASES",
    "P_H_JOINT",
    "P_H_READY",
    "P_H_SEARCH",
    "P_IDLE",
    "P_JOINT",
    "P_PAIRED",
    "P_PUSH",
    "P_SEARCH",
    "P_TRY",
    "P_WAIT",
    "READY",
    "REQUEST",
    "REQUESTER_PHASES",
    "SEARCH_PHASES",
    "START",
    "VARIANTS",
    "Acquiescence",
    "ActivitySuppression",
    "Choice",
    "Copy",
    "Factors",
    "HelpRequest",
    "Impatience",
    "ImpatienceReset",
    "Memo",
    "Message",
    "Mutant",
    "Options",
    "Reasons",
    "RobotState",
    "Rules",
    "SensoryFeedback",
    "State",
    "Variant",
    "blank_robot",
    "choices",
    "clock_cap",
    "help_slot",
    "initial",
    "is_terminal",
    "iter_choices",
    "options",
    "rules_of",
    "search_window",
    "slot_name",
    "slot_task",
    "step",
    "successors",
]
