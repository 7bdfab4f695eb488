#ifndef OPENMM_SHELL_SHELLWINDOWS_H_
#define OPENMM_SHELL_SHELLWINDOWS_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include <algorithm>
#include <climits>
#include <cstddef>
#include <vector>

namespace OpenMMShell {

/**
 * One end of an excitation window: at step, spring index becomes excited (change +1, a window's onStep)
 * or relaxed (change -1, its offStep).  What index counts is the list's owner's business (ShellLayout:
 * a spring slot; CpuShellBatch: a lane).
 * @private
 */
struct ShellTransition {
    long long step;
    int index;
    int change;
};

/**
 * The excitation windows of a set of springs as the host kernels evaluate them: a list of transitions
 * sorted by step, a cursor, and per spring the number of its windows open (1 inside a window, else 0;
 * windows of one spring do not overlap).  advance() applies the transitions up to the step being
 * evaluated, so an evaluation costs the transitions it passes, not the number of windows; when the step
 * goes back (or after replayNext()) the list is replayed from its start.  Each owner of a cursor moves it
 * alone, so cursors of different shells can be moved by different threads.
 * @private
 */
class ShellWindowCursor {
public:
    ShellWindowCursor() : transitions(NULL), size(0), next(0), lastStep(LLONG_MIN), replay(true) {
    }
    /**
     * Take a new list, [first, last) sorted by step, for springs 0 .. numIndices-1 (the caller keeps the
     * list alive and unchanged until the next assign()); the next advance() replays it.
     */
    void assign(const ShellTransition* first, const ShellTransition* last, int numIndices) {
        transitions = first;
        size = last-first;
        open.assign(numIndices, 0);
        replay = true;
    }
    /**
     * Make the next advance() replay the list (the caller's base parameters changed).
     */
    void replayNext() {
        replay = true;
    }
    bool empty() const {
        return size == 0;
    }
    /**
     * Move to stepCount.  Returns true when the list was replayed (every spring may have changed);
     * otherwise calls changed(index) for each transition applied, in order.
     */
    template <class Changed>
    bool advance(long long stepCount, Changed changed) {
        if (replay || stepCount < lastStep) {
            std::fill(open.begin(), open.end(), 0);
            for (next = 0; next < size && transitions[next].step <= stepCount; next++)
                open[transitions[next].index] += transitions[next].change;
            replay = false;
            lastStep = stepCount;
            return true;
        }
        for (; next < size && transitions[next].step <= stepCount; next++) {
            open[transitions[next].index] += transitions[next].change;
            changed(transitions[next].index);
        }
        lastStep = stepCount;
        return false;
    }
    /**
     * Whether spring index is excited at the step of the last advance().
     */
    bool isExcited(int index) const {
        return open[index] > 0;
    }
private:
    const ShellTransition* transitions;
    size_t size, next;
    std::vector<int> open;
    long long lastStep;
    bool replay;
};

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_SHELLWINDOWS_H_*/
