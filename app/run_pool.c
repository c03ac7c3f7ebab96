/* run_pool.c: the worker pool: start one process per job up to the worker count, read their
 * pipes, reap them, stop them all on SIGINT/SIGTERM. */
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "hypoload/arena.h"
#include "hypoload/term.h"
#include "run_state.h"

static volatile sig_atomic_t stop_signal;
static void on_stop(int sig) { stop_signal = sig; }

static void handle_line(Run *r, Slot *s, char *line) {
  if (line[0] == 'P') {
    int it;
    double obj, inf;
    if (sscanf(line + 1, "%d %lf %lf", &it, &obj, &inf) == 3) {
      s->prog = (RunProgress){it, obj, inf};
      double t = run_now();
      if (r->cfg->tty) { run_clear_area(r); run_draw_area(r); }
      else if (!r->cfg->quiet && t - s->last_print >= 2.0) {
        char txt[600];
        s->last_print = t;
        run_prog_text(r, s, txt, sizeof txt);
        run_event(r, txt);
      }
    }
  } else if (line[0] == 'D') {
    int st, it, off = 0;
    double obj, inf, el;
    char solver[64];
    if (sscanf(line + 1, "%d %d %lf %lf %lf %63s %n", &st, &it, &obj, &inf, &el, solver, &off) >= 6) {
      s->done_seen = 1;
      s->status = (RunStatus)st;
      s->stats.iterations = it;
      s->stats.objective = obj;
      s->stats.inf_pr = inf;
      s->elapsed = el;
      snprintf(s->stats.solver_status, sizeof s->stats.solver_status, "%s", strcmp(solver, "-") ? solver : "");
      const char *m = strchr(line, '\t');
      snprintf(s->msg, sizeof s->msg, "%s", m ? m + 1 : "");
    }
  }
}

static void drain(Run *r, Slot *s) {
  char buf[1024];
  ssize_t n = read(s->fd, buf, sizeof buf);
  if (n <= 0) {
    if (n < 0 && errno == EINTR) return;
    close(s->fd);
    s->fd = -1;
    return;
  }
  for (ssize_t i = 0; i < n; i++) {
    if (buf[i] == '\n') {
      s->line[s->nline] = 0;
      handle_line(r, s, s->line);
      s->nline = 0;
    } else if (s->nline + 1 < sizeof s->line) {
      s->line[s->nline++] = buf[i];
    }
  }
}

/* The worker of s has exited with wait status ws. */
static void reap(Run *r, Slot *s, int ws) {
  while (s->fd >= 0) drain(r, s);
  if (!s->done_seen) {
    char tmp[4096];
    run_worker_tmp(tmp, sizeof tmp, r->cfg->out_dir, s->hash, (long)s->pid);
    run_rm_flat_dir(tmp);
    s->elapsed = run_now() - s->t0;
    if (WIFSIGNALED(ws) && stop_signal && (WTERMSIG(ws) == SIGINT || WTERMSIG(ws) == SIGTERM)) {
      s->status = RUN_INTERRUPTED;
      snprintf(s->msg, sizeof s->msg, "interrupted");
    } else if (WIFSIGNALED(ws)) {
      s->status = RUN_CRASHED;
      snprintf(s->msg, sizeof s->msg, "worker killed by signal %d (%s)", WTERMSIG(ws), strsignal(WTERMSIG(ws)));
    } else {
      s->status = RUN_CRASHED;
      snprintf(s->msg, sizeof s->msg, "worker exited with status %d without a result", WEXITSTATUS(ws));
    }
  }
  s->pid = 0;
  r->running--;
  r->finished++;
  r->work += s->elapsed;
  char txt[900], key[400];
  snprintf(txt, sizeof txt, "[%zu/%zu] %-7s %s  (%d iter, %.1f s)%s%s", r->finished, r->total,
           run_status_name(s->status), term_safe(r->p->jobs[s->index].key, key, sizeof key), s->stats.iterations, s->elapsed,
           s->msg[0] ? "  " : "", s->msg);
  run_event(r, txt);
  if (!r->cfg->tty && !r->cfg->quiet) {
    run_bar_text(r, txt, sizeof txt);
    run_event(r, txt);
  }
}

static int start(Run *r, Slot *s) {
  int pfd[2];
  if (pipe(pfd)) return -1;
  fflush(stdout);
  fflush(stderr);
  pid_t pid = fork();
  if (pid < 0) { close(pfd[0]); close(pfd[1]); return -1; }
  if (pid == 0) {
    close(pfd[0]);
    for (size_t i = 0; i < r->nslots; i++) if (r->slots[i].fd >= 0) close(r->slots[i].fd);
    run_worker_main(r->p, r->cfg, s, pfd[1]);
    _exit(0);
  }
  close(pfd[1]);
  s->pid = pid;
  s->fd = pfd[0];
  s->t0 = run_now();
  s->last_print = s->t0;
  s->prog = (RunProgress){-1, NAN, NAN};
  s->stats = (RunStats){.iterations = -1, .objective = NAN, .inf_pr = NAN};
  r->running++;
  return 0;
}

/* Run the jobs of this rank on cfg->workers processes. */
static void pool(Run *r) {
  size_t next = 0;
  int workers = r->cfg->workers;
  struct pollfd *pf = hl_calloc(r->nslots + 1, sizeof *pf);
  Slot **who = hl_calloc(r->nslots + 1, sizeof *who);
  int stopping = 0;
  while (pf && who) {
    if (stop_signal && !stopping) {
      stopping = 1;
      run_clear_area(r);
      fprintf(stderr, "hypoload run: stopping (signal %d); finished jobs are kept, a rerun resumes\n",
              (int)stop_signal);
      for (size_t i = 0; i < r->nslots; i++) if (r->slots[i].pid) kill(r->slots[i].pid, SIGTERM);
    }
    while (!stopping && r->running < workers && next < r->nslots) {
      Slot *s = &r->slots[next++];
      if (!s->mine || s->status != RUN_PENDING) continue;
      if (start(r, s)) {
        s->status = RUN_ERROR;
        snprintf(s->msg, sizeof s->msg, "cannot start a worker: %s", strerror(errno));
        continue;
      }
      char txt[600], key[400];
      snprintf(txt, sizeof txt, "start   %s", term_safe(r->p->jobs[s->index].key, key, sizeof key));
      if (!r->cfg->quiet) run_event(r, txt);
    }
    if (r->running == 0) break;
    nfds_t n = 0;
    for (size_t i = 0; i < r->nslots; i++)
      if (r->slots[i].pid && r->slots[i].fd >= 0) { pf[n] = (struct pollfd){r->slots[i].fd, POLLIN, 0}; who[n++] = &r->slots[i]; }
    int pr = poll(pf, n, 250);
    if (pr > 0)
      for (nfds_t i = 0; i < n; i++) {
        if (!pf[i].revents) continue;
        drain(r, who[i]);
        /* End of file: the worker closes its pipe just before _exit, so wait for it now rather
         * than at the next poll timeout. */
        int ws;
        if (who[i]->fd < 0 && waitpid(who[i]->pid, &ws, 0) == who[i]->pid) reap(r, who[i], ws);
      }
    int ws;
    pid_t pid;
    while ((pid = waitpid(-1, &ws, WNOHANG)) > 0)
      for (size_t i = 0; i < r->nslots; i++) if (r->slots[i].pid == pid) { reap(r, &r->slots[i], ws); break; }
    if (r->cfg->tty) { run_clear_area(r); run_draw_area(r); }
  }
  hl_free(pf);
  hl_free(who);
  run_clear_area(r);
}

int run_pool(Run *r) {
  struct sigaction sa, old_int, old_term;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_stop;
  sigemptyset(&sa.sa_mask);
  stop_signal = 0;
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);
  pool(r);
  sigaction(SIGINT, &old_int, NULL);
  sigaction(SIGTERM, &old_term, NULL);
  return (int)stop_signal;
}
