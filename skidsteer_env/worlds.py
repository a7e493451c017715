"""PyBullet worlds owned by one Python object: connected, disconnected and never copied by it.

PyBullet numbers the worlds (client ids) of a process and hands a number out again once its
world is disconnected. An object that kept a number after its world closed (a copy, or a stale
object whose world was closed under it) would, closing, disconnect whichever world has the
number now: another simulator's. So every world is registered to the object that connected it
(by ``id()``: a copy is another object), only that object disconnects it, and the objects that
hold a world refuse to be copied or pickled (:class:`HoldsWorld`): a copy could only share the
world, and PyBullet's ``saveState``/``restoreState`` work within one world, not across two.
"""

from __future__ import annotations

from typing import Any

import pybullet as pb

_OWNERS: dict[int, int] = {}  # client id -> id() of the object that connected it


def connect(owner: object, method: int, **kwargs: Any) -> int:
    """``pybullet.connect(method, **kwargs)``, the new world registered to ``owner``."""
    client = pb.connect(method, **kwargs)
    if client >= 0:
        _OWNERS[client] = id(owner)
    return client


def owns(owner: object, client: int | None) -> bool:
    """``owner`` connected the world numbered ``client`` and has not disconnected it."""
    return client is not None and _OWNERS.get(client) == id(owner)


def disconnect(owner: object, client: int | None) -> bool:
    """Disconnect ``client`` if ``owner`` owns it (else nothing: the number may be another
    object's world by now); True if it did."""
    if not owns(owner, client):
        return False
    del _OWNERS[client]
    if pb.isConnected(client):
        pb.disconnect(client)
    return True


class HoldsWorld:
    """Refuses ``copy.copy``, ``copy.deepcopy``, ``pickle`` and ``cloudpickle`` (a TypeError
    saying what to do instead) while :meth:`_copy_refusal` gives a reason."""

    def _copy_refusal(self) -> str | None:
        """Why this object cannot be copied now (None: it can)."""
        return f"{type(self).__name__} holds a PyBullet world"

    def __reduce_ex__(self, protocol: Any) -> Any:
        # copy, deepcopy and both picklers all come here (no __copy__/__deepcopy__ defined)
        reason = self._copy_refusal()
        if reason is not None:
            raise TypeError(reason)
        return super().__reduce_ex__(protocol)
