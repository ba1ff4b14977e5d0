"""The kernel manager the notebooks run under: jupyter_client's, without the interrupt before shutdown.

jupyter_client's ``KernelManager.shutdown_kernel`` interrupts the kernel (SIGINT) before it asks it
to shut down, to stop any code still running. After papermill has run a notebook to its end nothing
is running, but a SIGINT that lands while the idle kernel handles a message is caught by ipykernel
and logged as "KeyboardInterrupt caught in kernel." on the console, now and then, for nothing.
"""

from __future__ import annotations

from jupyter_client.manager import AsyncKernelManager


class FinishedNotebookKernelManager(AsyncKernelManager):
    """nbclient's kernel manager (``NotebookClient.kernel_manager_class``), asked only to shut down
    kernels whose notebook has finished: it interrupts a kernel unless it is shutting down."""

    async def _async_interrupt_kernel(self) -> None:
        if self.shutting_down:  # set by shutdown_kernel before it interrupts
            return
        await super()._async_interrupt_kernel()
