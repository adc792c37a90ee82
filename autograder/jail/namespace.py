"""The jailed namespace as the hidden tests see it: names whose calls cross the boundary.

:func:`jail_namespace` maps each public name of a jailed notebook to a
:class:`RemoteFunction` (calling it calls the function in the jail, through
:meth:`autograder.jail.Jail.call`) or, for anything else, a :class:`NotCallable` that carries
only its type's name. :class:`autograder.plugin.StudentFunction` recognises a remote function
by its :meth:`~RemoteFunction.remote_call`.

Imports: the jail's :mod:`~autograder.jail.limits` (and, for types only,
:mod:`~autograder.jail.client`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from autograder.jail.limits import CallOutcome

if TYPE_CHECKING:
    from autograder.jail.client import Jail

__all__ = ["NotCallable", "RemoteFunction", "jail_namespace"]


class RemoteFunction:
    """A function of the jailed namespace, as the trusted side sees it: calls cross the boundary.

    :class:`autograder.plugin.StudentFunction` recognises it by :meth:`remote_call`.
    """

    def __init__(self, jail: Jail, name: str) -> None:
        self._jail, self.__name__ = jail, name

    def remote_call(
        self, args: tuple[Any, ...], kwargs: dict[str, Any], *, return_args: bool = False
    ) -> CallOutcome:
        """Call it in the jail; the :class:`CallOutcome`."""
        return self._jail.call(self.__name__, args, kwargs, return_args=return_args)

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        """Call the function in the jail; its decoded result.

        Raises
        ------
        RuntimeError
            The call failed in the jail (exception, crash, timeout); the message says how.
        """
        out = self.remote_call(args, kwargs)
        if not out.ok:
            raise RuntimeError(f"{self.__name__} failed in the jail: {out.exc_type}: {out.message}")
        return out.result

    def __repr__(self) -> str:
        return f"<jailed function {self.__name__}>"


class NotCallable:
    """A non-callable name of the jailed namespace (only its type name crosses)."""

    def __init__(self, type_name: str) -> None:
        self.labkit_type_name = type_name


def jail_namespace(jail: Jail) -> dict[str, Any]:
    """The namespace the hidden tests see: :class:`RemoteFunction` per callable name."""
    return {
        name: RemoteFunction(jail, name) if is_callable else NotCallable(type_name)
        for name, (type_name, is_callable) in jail.run().names.items()
    }
