"""Faster compiles of the step modules, with the same machine code: patches of two Numba functions.

`numba.core.ir_utils.copy_propagate` (Numba 0.68) finds the copies that reach each block by a fixed-point
iteration over the blocks, and deep-copies its {label: set of (name, name)} map at every round to test
convergence. Its sets hold tuples of strings, which are immutable, so a copy of each set is the same map;
the deep copy, though, walks every tuple of every set, at every round. On the step modules' pair and wall
passes (large prange bodies once their helpers are inlined) that is slow: measured on
dam_break_2d's step module (one process each, fresh cache), 39.5 s of CPU to compile, 6.22 s of it in
copy_propagate's 60 calls; with the copy below 31.8 s, 0.73 s in copy_propagate. `copy_propagate` below is
Numba's with `copy.deepcopy(out_copies)` replaced by a copy of each set; the analysis, and so the IR and the
machine code, are unchanged: tests/test_numba_compile.py runs both on every call of a prange loop's compile,
and both ran side by side on all 199 calls of dam_break_2d's and droplet_2d's step modules: all equal.

The second patch is of `InlineWorker.inline_function`, which inlines each call of an `inline="always"`
function (the passes' helpers, kernels and terms: ~200 calls in a pair pass). It runs the callee's untyped
pipeline, which makes a fresh IR, and then Numba's `inline_ir` deep-copies that IR twice: a copy to mutate, and
an "original" that its callers (InlineInlinables) throw away. Each copy is made block by block, so each block
gets its own deep copy of the whole scope (every variable of the callee). `_inline_fresh_ir` is `inline_ir`
without the two copies (the IR is its own: nobody else holds it), and returns None for the original. The IR
that comes out is the same: the LLVM IR of every compiled function of the steps of dam_break_2d, dam_break_3d,
droplet_2d and taylor_green_2d was equal with and without it, symbol names aside (PYTHONHASHSEED=0 for both:
string hashing orders some of Numba's sets, which changes the order of a parallel loop's arguments between
processes). Their step modules from a fresh cache, 1 thread, CPU s (Numba's -> this): 23.3 -> 20.3,
23.2 -> 20.2, 35.3 -> 30.3, 34.9 -> 29.9.

`install()` patches only the Numba sources it was written against (their SHA-256 below); any other Numba keeps
its own functions, which give the same result more slowly.
"""
import hashlib
import inspect

from numba.core import config, ir, ir_utils
from numba.core import inline_closurecall as icc  # its helpers by name at call time: only the checked Numba runs them
from numba.core.ir_utils import compute_cfg_from_blocks, init_copy_propagate_data

_numba_copy_propagate = ir_utils.copy_propagate
# sha256 (16 hex digits) of inspect.getsource(numba.core.ir_utils.copy_propagate) in Numba 0.68.1
NUMBA_SOURCE = "b607f90ff29db1ce"
_numba_inline_function = icc.InlineWorker.inline_function
# the same of InlineWorker.inline_ir and InlineWorker.inline_function
NUMBA_INLINE_SOURCES = ("26fd2b7600c9d929", "1b53f183258e659d")


def _snapshot(copies):
    return {label: set(s) for label, s in copies.items()}


def copy_propagate(blocks, typemap):
    """numba.core.ir_utils.copy_propagate: in_b = intersect(out of predec(B)), out_b = gen_b | (in_b - kill_b)
    to a fixed point; returns (in_copies, out_copies)."""
    cfg = compute_cfg_from_blocks(blocks)
    entry = cfg.entry_point()
    gen_copies, all_copies, kill_copies, in_copies, out_copies = init_copy_propagate_data(blocks, entry, typemap)
    old_point = None
    new_point = _snapshot(out_copies)
    while old_point != new_point:
        for label in blocks.keys():
            if label == entry:
                continue
            predecs = [i for i, _d in cfg.predecessors(label)]
            in_copies[label] = out_copies[predecs[0]].copy()
            for p in predecs:
                in_copies[label] &= out_copies[p]
            out_copies[label] = gen_copies[label] | (in_copies[label] - kill_copies[label])
        old_point = new_point
        new_point = _snapshot(out_copies)
    if config.DEBUG_ARRAY_OPT >= 1:
        print("copy propagate out_copies:", out_copies)
    return in_copies, out_copies


def _inline_fresh_ir(self, caller_ir, block, i, callee_ir, callee_freevars, arg_typs=None):
    """numba.core.inline_closurecall.InlineWorker.inline_ir (Numba 0.68.1) on a callee IR that is its own,
    without its two copies of it; returns (None, callee_blocks, var_dict, new_blocks)."""
    if self.validator is not None:
        self.validator(callee_ir)
    scope = block.scope
    instr = block.body[i]
    call_expr = instr.value
    callee_blocks = callee_ir.blocks

    # 1. relabel callee_ir by adding an offset
    max_label = max(ir_utils._the_max_label.next(), max(caller_ir.blocks.keys()))
    callee_blocks = icc.add_offset_to_labels(callee_blocks, max_label + 1)
    callee_blocks = icc.simplify_CFG(callee_blocks)
    callee_ir.blocks = callee_blocks
    min_label = min(callee_blocks.keys())
    max_label = max(callee_blocks.keys())
    ir_utils._the_max_label.update(max_label)
    self.debug_print("After relabel")
    icc._debug_dump(callee_ir)

    # 2. rename all local variables in callee_ir with new locals created in caller_ir
    callee_scopes = icc._get_all_scopes(callee_blocks)
    self.debug_print("callee_scopes = ", callee_scopes)
    assert (len(callee_scopes) == 1)
    callee_scope = callee_scopes[0]
    var_dict = {}
    for var in tuple(callee_scope.localvars._con.values()):
        if not (var.name in callee_freevars):
            inlined_name = icc._created_inlined_var_name(callee_ir.func_id.unique_name, var.name)
            new_var = scope.redefine(inlined_name, loc=var.loc)
            callee_scope.redefine(inlined_name, loc=var.loc)
            var_dict[var.name] = new_var
    self.debug_print("var_dict = ", var_dict)
    icc.replace_vars(callee_blocks, var_dict)
    self.debug_print("After local var rename")
    icc._debug_dump(callee_ir)

    # 3. replace formal parameters with actual arguments
    callee_func = callee_ir.func_id.func
    args = icc._get_callee_args(call_expr, callee_func, block.body[i].loc, caller_ir)

    # 4. Update typemap
    if self._permit_update_type_and_call_maps:
        if arg_typs is None:
            raise TypeError('arg_typs should have a value not None')
        self.update_type_and_call_maps(callee_ir, arg_typs)
        callee_blocks = callee_ir.blocks

    self.debug_print("After arguments rename: ")
    icc._debug_dump(callee_ir)

    icc._replace_args_with(callee_blocks, args)
    # 5. split caller blocks into two
    new_blocks = []
    new_block = ir.Block(scope, block.loc)
    new_block.body = block.body[i + 1:]
    new_label = icc.next_label()
    caller_ir.blocks[new_label] = new_block
    new_blocks.append((new_label, new_block))
    block.body = block.body[:i]
    block.body.append(ir.Jump(min_label, instr.loc))

    # 6. replace Return with assignment to LHS
    topo_order = icc.find_topo_order(callee_blocks)
    icc._replace_returns(callee_blocks, instr.target, new_label)
    if (instr.target.name in caller_ir._definitions
            and call_expr in caller_ir._definitions[instr.target.name]):
        caller_ir._definitions[instr.target.name].remove(call_expr)

    # 7. insert all new blocks, and add back definitions
    for label in topo_order:
        block = callee_blocks[label]
        block.scope = scope
        icc._add_definitions(caller_ir, block)
        caller_ir.blocks[label] = block
        new_blocks.append((label, block))
    self.debug_print("After merge in")
    icc._debug_dump(caller_ir)
    return None, callee_blocks, var_dict, new_blocks


def inline_function(self, caller_ir, block, i, function, arg_typs=None):
    """InlineWorker.inline_function: the callee's untyped passes (a fresh IR), inlined without copying it."""
    callee_ir = self.run_untyped_passes(function)
    freevars = function.__code__.co_freevars
    return _inline_fresh_ir(self, caller_ir, block, i, callee_ir, freevars, arg_typs=arg_typs)


def _source_hash(f):
    return hashlib.sha256(inspect.getsource(f).encode()).hexdigest()[:16]


def install():
    """Put copy_propagate in place of Numba's where Numba looks it up (ir_utils and the parfor passes), and
    inline_function in place of InlineWorker's, each where Numba's is the one it was written from; True when
    both are installed."""
    from numba.parfors import parfor

    worker = icc.InlineWorker
    done = True
    if ir_utils.copy_propagate is not copy_propagate:
        if _source_hash(_numba_copy_propagate) == NUMBA_SOURCE:
            ir_utils.copy_propagate = copy_propagate
            parfor.copy_propagate = copy_propagate
        else:
            done = False
    if worker.inline_function is not inline_function:
        if (_source_hash(worker.inline_ir), _source_hash(_numba_inline_function)) == NUMBA_INLINE_SOURCES:
            worker.inline_function = inline_function
        else:
            done = False
    return done
