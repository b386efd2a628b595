"""Matrix-product FLOPs actually executed by a piece of code, backward passes included.

`torch.utils.flop_counter.FlopCounterMode` installs module hooks that refuse `torch.autograd.grad` inside
a backward (the double backward of the autograd ∇f), so this counts with a bare dispatch mode instead:
every aten mm / addmm / bmm / baddbmm that runs while it is active, in whichever pass, at 2 FLOPs per
multiply-add. Elementwise work is not counted: the count is what bounds a step by the matmul peak.
"""

from __future__ import annotations

import torch
from torch.utils._python_dispatch import TorchDispatchMode

_aten = torch.ops.aten
# (overload packet, index of the first matrix operand): mm(a, b), addmm(bias, a, b), ...
_PRODUCTS = {_aten.mm: 0, _aten.bmm: 0, _aten.addmm: 1, _aten.baddbmm: 1}


class MatmulFlops(TorchDispatchMode):
    """Context manager; `.flops` holds the matrix-product FLOPs run inside it.

    Example: ``with MatmulFlops() as c: loss.backward()`` then ``c.flops``.
    """

    def __init__(self):
        super().__init__()
        self.flops = 0

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        first = _PRODUCTS.get(func.overloadpacket)
        if first is not None:
            a, b = args[first], args[first + 1]
            self.flops += 2 * a.numel() * b.shape[-1]  # (…, m, k) · (…, k, n): 2·…·m·k·n
        return func(*args, **(kwargs or {}))
